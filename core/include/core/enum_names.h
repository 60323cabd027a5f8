#pragma once
// One table of names per enum (wrap modes, filters, specular models, shading modes): the scene
// loader's choices, the writers (info, scene JSON, glTF extras) and the viewer's status line all read
// the same table, so a name is spelled once.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace core {

template <class E> struct EnumName {
    E value;
    const char* name;
};

// The name of `value` in `table` ("?" if it has none: a table missing a value is a bug its test finds).
template <class E, std::size_t N> constexpr const char* nameOf(const EnumName<E> (&table)[N], E value) {
    for (const EnumName<E>& e : table)
        if (e.value == value) return e.name;
    return "?";
}

// The value named `name`, or nullptr.
template <class E, std::size_t N> constexpr const E* valueOf(const EnumName<E> (&table)[N], std::string_view name) {
    for (const EnumName<E>& e : table)
        if (name == e.name) return &e.value;
    return nullptr;
}

// The first `count` names, in table order (the order the docs and error messages list them).
template <class E, std::size_t N>
std::vector<std::string> namesOf(const EnumName<E> (&table)[N], std::size_t count = N) {
    std::vector<std::string> names;
    for (std::size_t i = 0; i < count && i < N; ++i) names.push_back(table[i].name);
    return names;
}

} // namespace core
