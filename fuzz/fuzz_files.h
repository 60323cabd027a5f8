#pragma once
// Shared by the fuzz targets: one fuzz input can carry several files. The input is split at lines
// "%%file NAME"; the part before the first marker is the main file, each later part is written to
// NAME inside a scratch folder, so the loaders see real files (the scene's OBJ, its MTL, textures).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace fuzz {

struct Part {
    std::string name;     // relative path inside the scratch folder; empty for the main part
    std::string_view data;
};

// Splits at "\n%%file NAME\n". At most 8 named parts: more only slows the fuzzer down.
inline std::vector<Part> splitInput(std::string_view input) {
    constexpr std::string_view kMarker = "\n%%file ";
    std::vector<Part> parts;
    size_t pos = input.find(kMarker);
    parts.push_back({"", input.substr(0, pos)});
    while (pos != std::string_view::npos && parts.size() < 9) {
        size_t nameStart = pos + kMarker.size();
        size_t nameEnd = input.find('\n', nameStart);
        if (nameEnd == std::string_view::npos) break;
        std::string_view name = input.substr(nameStart, nameEnd - nameStart);
        size_t next = input.find(kMarker, nameEnd);
        std::string_view data =
            next == std::string_view::npos ? input.substr(nameEnd + 1) : input.substr(nameEnd + 1, next - nameEnd - 1);
        parts.push_back({std::string(name), data});
        pos = next;
    }
    return parts;
}

// A relative, normalized path with no ".." and only [A-Za-z0-9._-/], so a fuzz input never writes
// outside the scratch folder. Returns "" when nothing usable is left.
inline std::string safeName(const std::string& name) {
    std::string out;
    for (char c : name) {
        bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                  c == '_' || c == '-' || c == '/';
        if (ok) out += c;
    }
    std::filesystem::path p = std::filesystem::path(out).lexically_normal().relative_path();
    for (const auto& component : p)
        if (component == ".." || component == ".") return "";
    if (p.empty() || std::distance(p.begin(), p.end()) > 3) return "";
    return p.string();
}

// One scratch folder per process, emptied before each input.
class Scratch {
  public:
    Scratch() {
        std::string tmpl = (std::filesystem::temp_directory_path() / "shadediff-fuzz-XXXXXX").string();
        if (!mkdtemp(tmpl.data())) std::abort();
        dir_ = tmpl;
    }
    ~Scratch() {
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    const std::filesystem::path& dir() const { return dir_; }

    void clear() {
        std::error_code ec;
        for (const auto& entry : std::filesystem::directory_iterator(dir_, ec))
            std::filesystem::remove_all(entry.path(), ec);
    }
    // Writes `data` to dir/name, creating folders; false when the name collides with a folder.
    bool write(const std::string& name, std::string_view data) {
        std::error_code ec;
        std::filesystem::path file = dir_ / name;
        std::filesystem::create_directories(file.parent_path(), ec);
        if (ec || std::filesystem::is_directory(file, ec)) return false;
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out.write(data.data(), std::streamsize(data.size()));
        return bool(out);
    }

  private:
    std::filesystem::path dir_;
};

// Writes the named parts (not the main one) into the scratch folder.
inline void writeNamedParts(Scratch& scratch, const std::vector<Part>& parts) {
    for (size_t i = 1; i < parts.size(); ++i) {
        std::string name = safeName(parts[i].name);
        if (!name.empty()) scratch.write(name, parts[i].data);
    }
}

// Every target's start: the scratch folder emptied and the input split into its parts.
inline std::vector<Part> startInput(Scratch& scratch, const uint8_t* data, size_t size) {
    scratch.clear();
    return splitInput(std::string_view(reinterpret_cast<const char*>(data), size));
}

} // namespace fuzz
