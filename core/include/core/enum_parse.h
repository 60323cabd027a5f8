#pragma once
// An option's enum value from its name in the enum's table (core/enum_names.h): the value, or exit 2
// with the message the caller gives and the allowed names, in table order.
#include <cstddef>
#include <string>
#include <string_view>

#include "core/enum_names.h"
#include "core/error.h"

namespace core {

// The names in table order joined by ", ", the last two by `last` (", " or " or ").
template <class E, std::size_t N>
std::string joinedNames(const EnumName<E> (&table)[N], std::string_view last = ", ") {
    std::string out;
    for (std::size_t i = 0; i < N; ++i)
        out += (i == 0 ? "" : i + 1 == N ? std::string(last) : std::string(", ")) + std::string(table[i].name);
    return out;
}

// The value named `name`; otherwise fails (exit 2) with "<unknown> (allowed: a, b, c)".
template <class E, std::size_t N>
E valueOrFail(const EnumName<E> (&table)[N], std::string_view name, const std::string& unknown) {
    if (const E* value = valueOf(table, name)) return *value;
    fail(unknown + " (allowed: " + joinedNames(table) + ")");
}

} // namespace core
