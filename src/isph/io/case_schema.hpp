// io: the case-file schema, one entry per key (table, key, type, unit, default, valid range, the
// CaseConfig member it fills, how the resolved case writes it, its documentation line). The
// reader, the --set overrides, the resolved case and the key tables of docs/case-format.md are
// all driven by it.
#pragma once

#include "isph/io/case_config.hpp"

#include <array>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

namespace isph::io::schema
{

using Point = std::array<Real, 3>;

/// A key's value: absent (monostate), a float, an integer, a boolean, a string (choices and
/// names) or a point (2D points use the first two components).
using Value = std::variant<std::monostate, Real, long long, bool, std::string, Point>;

/// A number for messages and docs: integers without a decimal point, otherwise the shortest text
/// that reads back to the same double ("1e-08" in C form).
std::string plain_number(Real v);

/// An interval of valid values, for checks and messages.
struct Range
{
    Real lo = -std::numeric_limits<Real>::infinity();
    Real hi = std::numeric_limits<Real>::infinity();
    bool lo_open = false;
    bool hi_open = false;

    bool is_any() const;
    bool contains(Real v) const;
    /// "must be > 0", "must be in [0, 1]", ... (messages)
    std::string text() const;
    /// "> 0", "[0, 1]", "any", ... (docs)
    std::string doc_text() const;
};

Range any_number();
Range above(Real lo);
Range at_least(Real lo);
Range closed(Real lo, Real hi);
Range left_open(Real lo, Real hi);
Range right_open(Real lo, Real hi);
Range open_interval(Real lo, Real hi);

enum class Type
{
    real,    ///< a finite number (integers accepted)
    integer, ///< an integer in [min, max], or one of `choices` ("2", "3")
    boolean,
    choice, ///< a string, one of `choices`
    name,   ///< a string of [A-Za-z0-9_-]+
    text,   ///< any string
    point,  ///< an array of case.dimensions numbers
    shape,  ///< box / polygon / extrude, and a wall's motion_table: read and written by code
};

/// The default of a key: a value (which may depend on case.dimensions), required, or none (the
/// member keeps its initialiser, e.g. an empty optional).
struct Default
{
    enum class Kind
    {
        value,
        required,
        none,
    };
    Kind kind = Kind::none;
    Value in_2d;
    Value in_3d;

    const Value& in(int dimensions) const { return dimensions == 3 ? in_3d : in_2d; }
};

Default required();
Default none();
Default def(Real v);
Default def(int v);
Default def(long long v);
Default def(bool v);
Default def(const char* v);
Default def(Point v);
Default by_dimension(Value in_2d, Value in_3d);

/// The struct a key's member belongs to.
enum class Owner
{
    none, ///< read by code (sub-tables, shapes)
    config,
    fluid_region,
    wall,
    gauge,
    probe,
    support,
};

template <class T> constexpr Owner owner_of()
{
    if constexpr (std::is_same_v<T, CaseConfig>)
        return Owner::config;
    else if constexpr (std::is_same_v<T, FluidRegionSpec>)
        return Owner::fluid_region;
    else if constexpr (std::is_same_v<T, WallSpec>)
        return Owner::wall;
    else if constexpr (std::is_same_v<T, GaugeSpec>)
        return Owner::gauge;
    else if constexpr (std::is_same_v<T, ProbeSpec>)
        return Owner::probe;
    else if constexpr (std::is_same_v<T, SupportSpec>)
        return Owner::support;
    else
        static_assert(!sizeof(T), "not a struct of the case");
}

/// How a key's member is read and set through a Value.
struct Binding
{
    Owner owner = Owner::none;
    Value (*get)(const void* object) = nullptr;
    void (*set)(void* object, const Value& value) = nullptr;
};

namespace detail
{
template <class> struct member_traits;
template <class C, class T> struct member_traits<T C::*>
{
    using owner = C;
    using type = T;
};

template <class T> Value to_value(const T& v)
{
    if constexpr (std::is_same_v<T, bool>)
        return v;
    else if constexpr (std::is_integral_v<T>)
        return static_cast<long long>(v);
    else if constexpr (std::is_same_v<T, Real> || std::is_same_v<T, std::string> ||
                       std::is_same_v<T, Point>)
        return v;
    else // std::optional<Real> / std::optional<Point>
        return v ? Value(*v) : Value();
}

template <class T> void from_value(T& member, const Value& v)
{
    if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, Real> ||
                  std::is_same_v<T, std::string> || std::is_same_v<T, Point>)
        member = std::get<T>(v);
    else if constexpr (std::is_integral_v<T>)
        member = static_cast<T>(std::get<long long>(v));
    else if (std::holds_alternative<std::monostate>(v))
        member.reset();
    else
        member = std::get<typename T::value_type>(v);
}
} // namespace detail

/// The binding of a member, e.g. bind<&CaseConfig::relaxation>().
template <auto Member> Binding bind()
{
    using Traits = detail::member_traits<decltype(Member)>;
    using Owner_t = typename Traits::owner;
    return {owner_of<Owner_t>(),
            [](const void* o) -> Value
            { return detail::to_value(static_cast<const Owner_t*>(o)->*Member); },
            [](void* o, const Value& v)
            { detail::from_value(static_cast<Owner_t*>(o)->*Member, v); }};
}

/// How the resolved case writes a key.
enum class Resolved
{
    always,
    if_set,         ///< only when the value is present (an optional, a non-empty string)
    unless_default, ///< only when the value differs from the default (older cases hash the same)
    by_code,        ///< the condition depends on other keys: resolved_case_toml decides
};

/// One key of the case format.
struct Key
{
    std::string_view table = {}; ///< "ppe", "wall" (for [[wall]]), "box", "extrude"
    std::string_view key = {};
    Type type = Type::real;
    std::string_view unit = {}; ///< "s", "m^2/s", "dp", ...; empty when dimensionless
    Default def = {};
    Range range = {};                           ///< Type::real
    long long min = 0;                          ///< Type::integer
    long long max = 0;                          ///< Type::integer
    std::vector<std::string_view> choices = {}; ///< Type::choice, or Type::integer (e.g. "2", "3")
    Binding bind = {};
    Resolved resolved = Resolved::always;
    /// The resolved case writes this key after the table's other keys (the order its hash has).
    bool written_last = false;
    /// The resolved case writes "# key: note" where the key is absent (or at its default).
    std::string_view note = {};
    std::string_view doc = {};            ///< meaning (docs/case-format.md)
    std::string_view doc_type = {};       ///< type column where the type does not say it (shapes)
    std::string_view doc_default = {};    ///< default column where the default is derived later
    std::string_view doc_range = {};      ///< range column where a check in code sets the range
    std::string_view doc_range_more = {}; ///< appended to the range column (", unique among walls")
};

/// One table of the case format.
struct TableSpec
{
    std::string_view name;
    enum class Kind
    {
        plain, ///< [name]
        array, ///< [[name]]
        sub,   ///< an inline table inside an element: box, extrude
    } kind = Kind::plain;
    /// The resolved case writes the table only when one of its keys differs from its default.
    bool written_unless_default = false;
};

/// Every table, in the order of the resolved case and of docs/case-format.md.
const std::vector<TableSpec>& tables();

/// Every key, table by table in the order of tables(); within a table in the order that error
/// messages list the valid keys in.
const std::vector<Key>& keys();

/// The keys of one table (empty for an unknown table).
const std::vector<const Key*>& keys_of(std::string_view table);

/// The entry of table.key; throws std::logic_error when there is none (a bug).
const Key& key(std::string_view table, std::string_view key);

/// The key's value as TOML text ("0.05", "\"amg\"", "[0.0, -9.81]").
std::string toml_text(const Value& v, int dimensions);

/// Shortest text that reads back to the same double, always a TOML float.
std::string toml_real(Real v);

/// A TOML basic string literal.
std::string toml_string(std::string_view s);

/// The markdown table (header, separator, one row per key) of `table` for docs/case-format.md.
std::string markdown_table(std::string_view table);

/// `doc` with every generated block, from "<!-- schema-table: NAME -->" to
/// "<!-- end schema-table -->", replaced by markdown_table(NAME).
std::string with_generated_tables(const std::string& doc);

} // namespace isph::io::schema
