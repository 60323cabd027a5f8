#pragma once
// The scene facts an image file carries beside its pixels: the objects' names, indexed by object
// id - 1 (the object.id layer's numbering), stored in an EXR as the string attribute
// "shadediff:objects" holding a JSON array of names. Other formats carry no metadata.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"

namespace core {

struct Scene;

inline constexpr const char* kObjectNamesAttribute = "shadediff:objects";

// The name of each object of a scene (index = object id - 1): its shape ("plane", "sphere"), a
// mesh's OBJ file name without extension; a name that several objects share gets "#ID" appended to
// each ("sphere#2", "sphere#3") so that every name picks one object.
std::vector<std::string> objectNames(const Scene& scene);

// writeFrame / writeImage storing `objectNames` in an EXR (ignored for other formats).
void writeFrame(const Frame& frame, const std::filesystem::path& file, const std::optional<std::string>& aov,
                const std::vector<std::string>& objectNames);
void writeImage(const Image& image, const std::filesystem::path& file, const std::vector<std::string>& objectNames);

// readImage that also returns the file's object names (empty when it has none). Malformed names
// metadata (no JSON array of non-empty strings) is an exit-2 error naming the file, unless
// `namesProblem` is given: then the names are empty and it holds the problem (the pixels are fine;
// only what needs the names, such as compare --object NAME, reports it).
Image readImage(const std::filesystem::path& file, const ChannelSelector& select, std::vector<std::string>& objectNames,
                std::string* namesProblem = nullptr);

// A name as text output shows it: control characters (NUL, newline, escape, DEL, ...) written as
// \xNN and a backslash as \\, so a name from a file can neither cut nor forge a line of a summary.
std::string printableName(const std::string& name);

} // namespace core
