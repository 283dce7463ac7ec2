// io: read a TOML case file into a validated CaseConfig; write the resolved case back.
// Every key is read, checked and written through its entry in the case schema (case_schema.cpp);
// what stays here is the shapes, the checks across keys and the --set addressing.
#ifndef TOML_HEADER_ONLY
#define TOML_HEADER_ONLY 0 // Debian ships toml++ compiled: link with -ltomlplusplus
#endif

#include "isph/io/case_file.hpp"
#include "isph/io/case_schema.hpp"

#include "isph/core/build_info.hpp"
#include "isph/core/error.hpp"
#include "isph/geometry/mesh.hpp"
#include "isph/geometry/shape.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace isph::io
{
namespace
{

constexpr Real inf = std::numeric_limits<Real>::infinity();

/// Source path given to values parsed from --set; the override text follows it.
constexpr std::string_view set_marker = "--set ";

// ---------------------------------------------------------------------------------------------
// The valid keys of every table, from the schema (case_schema.cpp).

using KeyList = std::vector<std::string>;
using schema::plain_number;
using schema::Range;
using schema::toml_real;
using schema::toml_string;
using schema::Value;

/// Top-level tables, in the order of the documentation and of the resolved case.
const KeyList& top_tables()
{
    static const KeyList keys = []
    {
        KeyList k;
        for (const auto& t : schema::tables())
            if (t.kind != schema::TableSpec::Kind::sub)
                k.emplace_back(t.name);
        return k;
    }();
    return keys;
}

/// True for the tables written [[name]] (arrays of tables).
bool is_array_section(std::string_view name)
{
    for (const auto& t : schema::tables())
        if (t.name == name)
            return t.kind == schema::TableSpec::Kind::array;
    return false;
}

/// Valid keys of a top-level table or of the sub-tables "box" and "extrude".
const KeyList& schema_keys(std::string_view table)
{
    static const std::map<std::string, KeyList, std::less<>> lists = []
    {
        std::map<std::string, KeyList, std::less<>> m;
        for (const auto& t : schema::tables())
            for (const schema::Key* k : schema::keys_of(t.name))
                m[std::string(t.name)].emplace_back(k->key);
        return m;
    }();
    return lists.find(table)->second;
}

bool contains(const KeyList& list, std::string_view key)
{
    return std::find(list.begin(), list.end(), key) != list.end();
}

std::string join(const KeyList& list)
{
    std::string s;
    for (const auto& k : list)
        s += (s.empty() ? "" : ", ") + k;
    return s;
}

/// Levenshtein distance.
std::size_t edit_distance(std::string_view a, std::string_view b)
{
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i)
    {
        std::size_t diag = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j)
        {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diag = up;
        }
    }
    return row[b.size()];
}

/// The candidate `word` is a prefix of, else the nearest within edit
/// distance 3 and shorter than the word (first on ties).
std::optional<std::string> nearest(std::string_view word, const KeyList& candidates)
{
    if (word.size() >= 2) // a prefix ("slip" for "slip_ratio") beats an unrelated short key
        for (const auto& c : candidates)
            if (c.size() > word.size() && c.compare(0, word.size(), word) == 0)
                return c;
    std::optional<std::string> best;
    std::size_t best_distance = 4;
    for (const auto& c : candidates)
    {
        const std::size_t d = edit_distance(word, c);
        if (d < best_distance && d < word.size())
        {
            best_distance = d;
            best = c;
        }
    }
    return best;
}

/// "unknown key 'fluid.densty' — did you mean 'density'?"; `table` is empty at the top level.
std::string unknown_key_message(const std::string& full_key, std::string_view key,
                                std::string_view table, bool is_table)
{
    std::string msg =
        std::string("unknown ") + (is_table ? "table" : "key") + " '" + full_key + "'";
    const KeyList& valid = table.empty() ? top_tables() : schema_keys(table);
    const bool section_level = table.empty() || contains(top_tables(), table);
    if (section_level && !contains(valid, key))
    {
        for (const auto& other : top_tables())
            if (other != table && contains(schema_keys(other), key))
                return msg + " — '" + std::string(key) + "' belongs in " +
                       (is_array_section(other) ? "[[" + other + "]]" : "[" + other + "]");
    }
    if (auto s = nearest(key, valid))
        return msg + " — did you mean '" + *s + "'?";
    return msg + "; valid " + (table.empty() ? "tables" : "keys") + ": " + join(valid);
}

// ---------------------------------------------------------------------------------------------
// Text of values.

/// The value as written (TOML syntax), shortened for messages.
std::string repr(const toml::node& n)
{
    std::string s;
    if (const auto* v = n.as_string())
        s = toml_string(v->get());
    else if (const auto* i = n.as_integer())
        s = std::to_string(i->get());
    else if (const auto* f = n.as_floating_point())
        s = toml_real(f->get());
    else if (const auto* b = n.as_boolean())
        s = b->get() ? "true" : "false";
    else if (n.is_table())
        s = "{...}";
    else if (const auto* a = n.as_array())
    {
        s = "[";
        for (std::size_t i = 0; i < a->size(); ++i)
            s += (i == 0 ? "" : ", ") + repr(*a->get(i));
        s += "]";
    }
    else
    {
        std::ostringstream os;
        n.visit([&](const auto& x) { os << x; });
        s = os.str();
    }
    if (s.size() > 80)
        s = s.substr(0, 77) + "...";
    return s;
}

/// "a string", "an integer", ...
std::string type_name(const toml::node& n)
{
    switch (n.type())
    {
    case toml::node_type::string:
        return "a string";
    case toml::node_type::integer:
        return "an integer";
    case toml::node_type::floating_point:
        return "a float";
    case toml::node_type::boolean:
        return "a boolean";
    case toml::node_type::array:
        return "an array";
    case toml::node_type::table:
        return "a table";
    case toml::node_type::date:
        return "a date";
    case toml::node_type::time:
        return "a time";
    case toml::node_type::date_time:
        return "a date-time";
    default:
        return "nothing";
    }
}

/// "a string \"abc\"" for "found ..." in type errors.
std::string found(const toml::node& n)
{
    return n.is_table() ? type_name(n) : type_name(n) + " " + repr(n);
}

std::string unit_suffix(std::string_view unit)
{
    return unit.empty() ? "" : " (" + std::string(unit) + ")";
}

/// Layout of a point for messages.
std::string layout(int dims)
{
    return dims == 3 ? "[x, y, z]" : "[x, z]";
}

// ---------------------------------------------------------------------------------------------
// Reading values with located errors.

/// The override text if `n` came from --set, else empty.
std::string set_origin(const toml::node& n)
{
    const auto& path = n.source().path;
    if (path && path->rfind(set_marker, 0) == 0)
        return path->substr(set_marker.size());
    return {};
}

/// File name and dimensions shared by all reads of one case; raises located errors.
class Reader
{
public:
    explicit Reader(std::string file) : file_(std::move(file)) {}

    const std::string& file() const { return file_; }

    /// Line of a node in the case file; 0 when absent or from --set.
    long line_of(const toml::node* n) const
    {
        if (n == nullptr || !set_origin(*n).empty())
            return 0;
        return static_cast<long>(n->source().begin.line);
    }

    /// Throw an InputError located at `n` (which may be null).
    [[noreturn]] void fail(const toml::node* n, const std::string& key, std::string message) const
    {
        if (n != nullptr)
        {
            const std::string origin = set_origin(*n);
            if (!origin.empty())
                message += " (from --set '" + origin + "')";
        }
        throw InputError(file_, line_of(n), key, message);
    }

    int dims = 2; ///< case.dimensions, once read

private:
    std::string file_;
};

/// A table being read: where it is, its dotted prefix ("fluid", "wall[1]").
class Table
{
public:
    /// `schema` names the table's keys in the schema: "wall" for "wall[1]", "box", ...
    Table(const Reader& r, const toml::node* node, std::string prefix, std::string_view schema)
        : r_(r), node_(node), prefix_(std::move(prefix)), schema_(schema)
    {
        if (node_ != nullptr)
        {
            table_ = node_->as_table();
            if (table_ == nullptr)
                r_.fail(node_, prefix_, "wrong type: expected a table, found " + found(*node_));
        }
    }

    const Reader& reader() const { return r_; }
    const std::string& prefix() const { return prefix_; }
    long line() const { return r_.line_of(node_); }

    /// The node of `key`, or null.
    const toml::node* get(std::string_view key) const
    {
        return table_ != nullptr ? table_->get(key) : nullptr;
    }
    /// The full dotted key.
    std::string key(std::string_view k) const { return prefix_ + "." + std::string(k); }

    /// Throw "missing required key" at the line of this table.
    [[noreturn]] void missing(std::string_view k, const std::string& hint) const
    {
        std::string msg = "missing required key";
        if (table_ == nullptr)
            msg += " (no [" + prefix_ + "] table)";
        r_.fail(node_, key(k), msg + ": " + hint);
    }

    /// The schema entry of `k` in this table.
    const schema::Key& spec(std::string_view k) const { return schema::key(schema_, k); }
    /// The schema's keys of this table.
    const std::vector<const schema::Key*>& specs() const { return schema::keys_of(schema_); }

    /// Record that `k` has been read (or deliberately left to code).
    void handled(std::string_view k) const { handled_.push_back(k); }
    bool was_handled(std::string_view k) const
    {
        return std::find(handled_.begin(), handled_.end(), k) != handled_.end();
    }

private:
    const Reader& r_;
    const toml::node* node_ = nullptr;
    const toml::table* table_ = nullptr;
    std::string prefix_;
    std::string schema_;
    mutable std::vector<std::string_view> handled_;
};

/// A finite number; integers are accepted.
Real to_real(const Reader& r, const toml::node& n, const std::string& key)
{
    if (const auto* i = n.as_integer())
        return static_cast<Real>(i->get());
    if (const auto* f = n.as_floating_point())
    {
        if (!std::isfinite(f->get()))
            r.fail(&n, key, "value " + repr(n) + " is not a finite number");
        return f->get();
    }
    r.fail(&n, key, "wrong type: expected a number (float or integer), found " + found(n));
}

/// An integer; a float is an error even when integral.
long long to_int(const Reader& r, const toml::node& n, const std::string& key)
{
    if (const auto* i = n.as_integer())
        return i->get();
    std::string msg = "wrong type: expected an integer, found " + found(n);
    if (const auto* f = n.as_floating_point();
        f != nullptr && std::isfinite(f->get()) && f->get() == std::floor(f->get()))
        msg += " (write it without a decimal point)";
    r.fail(&n, key, msg);
}

bool to_bool(const Reader& r, const toml::node& n, const std::string& key)
{
    if (const auto* b = n.as_boolean())
        return b->get();
    r.fail(&n, key, "wrong type: expected a boolean (true or false), found " + found(n));
}

std::string to_string(const Reader& r, const toml::node& n, const std::string& key)
{
    if (const auto* s = n.as_string())
        return s->get();
    r.fail(&n, key, "wrong type: expected a string, found " + found(n));
}

/// An array of `count` numbers into {a0, a1, (a2 | 0)}; `what` describes it for messages.
std::array<Real, 3> to_vec(const Reader& r, const toml::node& n, const std::string& key,
                           std::size_t count, const std::string& what)
{
    const auto* a = n.as_array();
    if (a == nullptr)
        r.fail(&n, key, "wrong type: expected an array of " + what + ", found " + found(n));
    if (a->size() != count)
        r.fail(&n, key,
               "wrong array size: expected " + what + ", found " + std::to_string(a->size()) +
                   " element" + (a->size() == 1 ? "" : "s") + " " + repr(n));
    std::array<Real, 3> v{0, 0, 0};
    for (std::size_t i = 0; i < count; ++i)
        v[i] = to_real(r, *a->get(i), key + "[" + std::to_string(i) + "]");
    return v;
}

/// Description of a point array in the case's dimensions.
std::string point_what(int dims)
{
    return std::to_string(dims) + " numbers " + layout(dims) +
           " (case.dimensions = " + std::to_string(dims) + ")";
}

/// "\"a\" | \"b\"" for messages.
std::string quoted_choices(const std::vector<std::string_view>& choices)
{
    std::string quoted;
    for (const auto c : choices)
        quoted += (quoted.empty() ? "" : " | ") + toml_string(c);
    return quoted;
}

/// "2 or 3" for messages.
std::string or_choices(const std::vector<std::string_view>& choices)
{
    std::string s;
    for (const auto c : choices)
        s += (s.empty() ? "" : " or ") + std::string(c);
    return s;
}

/// What a missing required key of this entry should be.
std::string missing_hint(const schema::Key& k, int dims, const Range& range, std::string_view unit)
{
    switch (k.type)
    {
    case schema::Type::real:
        return range.is_any() ? "a number" + unit_suffix(unit)
                              : "a number that " + range.text() + unit_suffix(unit);
    case schema::Type::integer:
        if (!k.choices.empty())
            return or_choices(k.choices);
        return "an integer in [" + std::to_string(k.min) + ", " + std::to_string(k.max) + "]";
    case schema::Type::boolean:
        return "true or false";
    case schema::Type::choice:
        return "one of " + quoted_choices(k.choices);
    case schema::Type::name:
        return "a string of letters, digits, '_' and '-'";
    case schema::Type::text:
        return "a string";
    case schema::Type::point:
        return "an array of " + point_what(dims);
    case schema::Type::shape:
        break;
    }
    throw std::logic_error("case schema: a shape is read by code");
}

bool is_name(const std::string& v)
{
    return !v.empty() && std::all_of(v.begin(), v.end(),
                                     [](char c)
                                     {
                                         return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                                                (c >= '0' && c <= '9') || c == '_' || c == '-';
                                     });
}

/// The value of entry `k` in table `t`, checked against the entry's type and range (or `range`
/// and `unit` where a check in code sets them); the entry's default when absent, monostate when
/// absent without a default. A missing required key is an error.
Value read_value(const Table& t, const schema::Key& k, const Range& range, std::string_view unit)
{
    const Reader& r = t.reader();
    t.handled(k.key);
    const toml::node* n = t.get(k.key);
    if (n == nullptr)
    {
        if (k.def.kind == schema::Default::Kind::required)
            t.missing(k.key, missing_hint(k, r.dims, range, unit));
        return k.def.kind == schema::Default::Kind::value ? k.def.in(r.dims) : Value();
    }
    const std::string full = t.key(k.key);
    switch (k.type)
    {
    case schema::Type::real:
    {
        const Real v = to_real(r, *n, full);
        if (!range.contains(v))
            r.fail(n, full,
                   "value " + repr(*n) + " is out of range: " + range.text() + unit_suffix(unit));
        return v;
    }
    case schema::Type::integer:
    {
        const long long v = to_int(r, *n, full);
        if (!k.choices.empty())
        {
            if (!contains(KeyList(k.choices.begin(), k.choices.end()), std::to_string(v)))
                r.fail(n, full,
                       "value " + repr(*n) + " is not valid: must be " + or_choices(k.choices));
        }
        else if (v < k.min || v > k.max)
            r.fail(n, full,
                   "value " + repr(*n) + " is out of range: must be an integer in [" +
                       std::to_string(k.min) + ", " + std::to_string(k.max) + "]");
        return v;
    }
    case schema::Type::boolean:
        return to_bool(r, *n, full);
    case schema::Type::choice:
    {
        std::string v = to_string(r, *n, full);
        const KeyList choices(k.choices.begin(), k.choices.end());
        if (!contains(choices, v))
        {
            std::string msg =
                "value " + repr(*n) + " is not valid: must be one of " + quoted_choices(k.choices);
            if (auto s = nearest(v, choices))
                msg += " — did you mean '" + *s + "'?";
            r.fail(n, full, msg);
        }
        return v;
    }
    case schema::Type::text:
        return to_string(r, *n, full);
    case schema::Type::name:
    {
        std::string v = to_string(r, *n, full);
        if (!is_name(v))
            r.fail(n, full,
                   "value " + repr(*n) +
                       " is not a valid name: use only letters, digits, '_' and '-'");
        return v;
    }
    case schema::Type::point:
        return to_vec(r, *n, full, static_cast<std::size_t>(r.dims), point_what(r.dims));
    case schema::Type::shape:
        break;
    }
    throw std::logic_error("case schema: a shape is read by code");
}

Value read_value(const Table& t, const schema::Key& k)
{
    return read_value(t, k, k.range, k.unit);
}

/// Read `key` of `t` into its member of `object` (a CaseConfig, WallSpec, ...).
template <class Object>
void read(const Table& t, Object& object, std::string_view key, const Range& range,
          std::string_view unit)
{
    const schema::Key& k = t.spec(key);
    if (k.bind.owner != schema::owner_of<Object>())
        throw std::logic_error("case schema: " + t.key(key) + " is not a member of this struct");
    const Value v = read_value(t, k, range, unit);
    if (!std::holds_alternative<std::monostate>(v))
        k.bind.set(&object, v);
}

template <class Object> void read(const Table& t, Object& object, std::string_view key)
{
    const schema::Key& k = t.spec(key);
    read(t, object, key, k.range, k.unit);
}

/// Read the keys of `t` not read yet that fill a member, in the schema's order.
template <class Object> void read_rest(const Table& t, Object& object)
{
    for (const schema::Key* k : t.specs())
        if (k->bind.owner != schema::Owner::none && !t.was_handled(k->key))
            read(t, object, k->key);
}

/// A number of a sub-table read by code (box, extrude).
Real read_real(const Table& t, std::string_view key)
{
    return std::get<Real>(read_value(t, t.spec(key)));
}

// ---------------------------------------------------------------------------------------------
// Shapes.

BoxSpec read_box(const Reader& r, const toml::node& n, const std::string& key)
{
    const Table t(r, &n, key, "box");
    BoxSpec box;
    box.min = std::get<schema::Point>(read_value(t, t.spec("min")));
    box.max = std::get<schema::Point>(read_value(t, t.spec("max")));
    static const char* axes2[] = {"x", "z"};
    static const char* axes3[] = {"x", "y", "z"};
    for (int i = 0; i < r.dims; ++i)
        if (!(box.min[i] < box.max[i]))
        {
            const std::string axis = r.dims == 3 ? axes3[i] : axes2[i];
            r.fail(t.get("max"), t.key("max"),
                   "box min must be < max in every component: " + axis + " min = " +
                       plain_number(box.min[i]) + ", max = " + plain_number(box.max[i]));
        }
    return box;
}

PolygonSpec read_polygon(const Reader& r, const toml::node& n, const std::string& key)
{
    const auto* a = n.as_array();
    if (a == nullptr)
        r.fail(&n, key, "wrong type: expected an array of [x, z] vertices, found " + found(n));
    if (a->size() < 3)
        r.fail(&n, key,
               "a polygon needs at least 3 vertices [x, z], found " + std::to_string(a->size()));
    PolygonSpec p;
    Real lo_x = inf, hi_x = -inf, lo_z = inf, hi_z = -inf;
    for (std::size_t i = 0; i < a->size(); ++i)
    {
        const auto v = to_vec(r, *a->get(i), key + "[" + std::to_string(i) + "]", 2,
                              "2 numbers [x, z] (a vertex)");
        p.vertices.push_back({v[0], v[1]});
        lo_x = std::min(lo_x, v[0]);
        hi_x = std::max(hi_x, v[0]);
        lo_z = std::min(lo_z, v[1]);
        hi_z = std::max(hi_z, v[1]);
    }
    if (hi_x == lo_x || hi_z == lo_z)
        r.fail(&n, key, "the polygon has zero area (its vertices are collinear or repeated)");
    // The geometry's own test of a simple polygon (no crossing edges, no repeated vertex,
    // non-zero area), so that `isph check` refuses what the set-up would.
    try
    {
        (void)geometry::make_polygon(p.vertices);
    }
    catch (const InputError& e)
    {
        std::string what = e.what();
        if (what.rfind("polygon: ", 0) == 0)
            what = "the " + what.replace(0, 9, "polygon ");
        r.fail(&n, key, what);
    }
    return p;
}

/// FNV-1a, 64 bits, of a file's bytes (the resolved case names a mesh file's contents).
std::uint64_t file_hash(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (char c; in.get(c);)
        h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
    return h;
}

/// The [[wall]] mesh key: its file name now; the file is read once the placing keys are read.
std::optional<MeshSpec> read_mesh_key(const Table& t)
{
    const Reader& r = t.reader();
    const toml::node* m = t.get("mesh");
    t.handled("mesh");
    if (m == nullptr)
        return std::nullopt;
    const auto file = m->value<std::string>();
    if (!file || file->empty())
        r.fail(m, t.key("mesh"),
               "wrong type: expected the name of a mesh file (a string ending in .stl or .obj), "
               "found " +
                   found(*m));
    if (r.dims != 3)
        r.fail(m, t.key("mesh"),
               "a mesh wall needs case.dimensions = 3; a 2D case gives the wall's x-z section as "
               "a 'polygon'");
    MeshSpec spec;
    spec.file = *file;
    return spec;
}

/// Read, place and check the wall's mesh file (relative to the case file's folder), so that
/// `isph check` refuses what the set-up would; the errors name the case file, line and key.
void load_mesh(const Table& t, WallSpec& w)
{
    const Reader& r = t.reader();
    const toml::node* m = t.get("mesh");
    if (!w.mesh)
    {
        for (const char* k : {"mesh_scale", "mesh_rotation", "mesh_translation"})
            if (const toml::node* n = t.get(k))
                r.fail(n, t.key(k), "'" + std::string(k) + "' applies only to a 'mesh' wall");
        return;
    }
    MeshSpec& spec = *w.mesh;
    const std::filesystem::path file(spec.file);
    spec.path = (file.is_absolute() ? file : std::filesystem::path(r.file()).parent_path() / file)
                    .lexically_normal()
                    .string();
    try
    {
        const geometry::TriangleMesh raw = geometry::read_mesh(spec.path);
        auto placed = std::make_shared<geometry::TriangleMesh>(
            geometry::placed(raw, w.mesh_scale, w.mesh_rotation, w.mesh_translation));
        const geometry::MeshSummary sum = geometry::check_solid_mesh(*placed);
        spec.shells = sum.shells;
        spec.volume = sum.volume;
        for (std::size_t d = 0; d < 3; ++d)
        {
            spec.lo[d] = sum.lo[static_cast<int>(d)];
            spec.hi[d] = sum.hi[static_cast<int>(d)];
        }
        spec.mesh = std::move(placed);
    }
    catch (const InputError& e)
    {
        std::string what = e.what();
        if (what.rfind(spec.path, 0) != 0 && what.find("'" + spec.path + "'") == std::string::npos)
            what = "mesh file '" + spec.path + "': " + what;
        r.fail(m, t.key("mesh"), what);
    }
    spec.hash = file_hash(spec.path);
}

void read_free_body(const Table& t, WallSpec& w);

/// A table law's rows from a CSV file (motion_table_file, relative to the case file's folder):
/// one row of `width` numbers per line, '#' comments, blank lines and one header line of names
/// allowed; times strictly increasing from >= 0, at least two rows. Errors name the file's
/// line.
void read_motion_table_file(const Table& t, WallSpec& w, std::size_t width,
                            const std::string& row_what)
{
    const Reader& r = t.reader();
    const toml::node* n = t.get("motion_table_file");
    const std::filesystem::path file(w.motion_table_file);
    w.motion_table_path =
        (file.is_absolute() ? file : std::filesystem::path(r.file()).parent_path() / file)
            .lexically_normal()
            .string();
    std::ifstream in(w.motion_table_path);
    if (!in)
        r.fail(n, t.key("motion_table_file"),
               "cannot open the motion table '" + w.motion_table_path + "'");
    std::string line;
    long number = 0;
    bool header_allowed = true;
    const auto fail = [&](const std::string& what)
    { throw InputError(w.motion_table_path, number, t.key("motion_table_file"), what); };
    while (std::getline(in, line))
    {
        ++number;
        if (const auto hash = line.find('#'); hash != std::string::npos)
            line.erase(hash);
        if (line.find_first_not_of(" \t\r") == std::string::npos)
            continue;
        std::vector<Real> v;
        std::stringstream fields(line);
        std::string field;
        bool numeric = true;
        while (std::getline(fields, field, ','))
        {
            char* end = nullptr;
            const double x = std::strtod(field.c_str(), &end);
            while (end != nullptr && (*end == ' ' || *end == '\t' || *end == '\r'))
                ++end;
            if (end == field.c_str() || (end != nullptr && *end != '\0') || !std::isfinite(x))
                numeric = false;
            v.push_back(x);
        }
        if (!numeric && header_allowed && w.motion_table.empty())
        {
            header_allowed = false; // a header line of column names
            continue;
        }
        if (!numeric || v.size() != width)
            fail("expected a row of " + row_what + " separated by commas, found '" + line + "'");
        if (w.motion_table.empty() && v[0] < 0)
            fail("the table's first time must be >= 0, found " + plain_number(v[0]));
        if (!w.motion_table.empty() && !(v[0] > w.motion_table.back()[0]))
            fail("the table's times must increase strictly: t = " + plain_number(v[0]) +
                 " s follows t = " + plain_number(w.motion_table.back()[0]) + " s");
        std::array<Real, 4> row{0, 0, 0, 0};
        for (std::size_t j = 0; j < width; ++j)
            row[j] = v[j];
        w.motion_table.push_back(row);
        header_allowed = false;
    }
    if (w.motion_table.size() < 2)
        r.fail(n, t.key("motion_table_file"),
               "a motion table needs at least 2 rows, '" + w.motion_table_path + "' has " +
                   std::to_string(w.motion_table.size()));
}

/// A wall's motion keys (docs/bodies.md): each law's own keys, and none of them on a fixed wall.
void read_motion(const Table& t, WallSpec& w)
{
    const Reader& r = t.reader();
    t.handled("motion_table");
    t.handled("motion_table_file");
    if (const toml::node* f = t.get("motion_table_file"))
    {
        const auto v = f->value<std::string>();
        if (!v || v->empty())
            r.fail(f, t.key("motion_table_file"),
                   "wrong type: expected a file name (a string), found " + found(*f));
        w.motion_table_file = *v;
    }
    static const char* const law_keys[] = {"motion_law",   "motion_velocity",  "motion_start",
                                           "motion_end",   "motion_amplitude", "motion_period",
                                           "motion_phase", "motion_table",     "motion_table_file"};
    static const char* const free_keys[] = {"density",  "mass",     "added_mass",
                                            "friction", "substeps", "support"};
    if (w.motion != "free")
        for (const char* k : free_keys)
            if (const toml::node* n = t.get(k))
                r.fail(n, t.key(k),
                       std::string("'") + k +
                           "' is only valid with motion = \"free\" (this wall is " + w.motion +
                           ")");
    if (w.motion == "fixed" || w.motion == "free")
    {
        for (const char* k : law_keys)
            if (const toml::node* n = t.get(k))
                r.fail(n, t.key(k),
                       std::string("'") + k +
                           "' is only valid with motion = \"prescribed\" (this wall is " +
                           w.motion + ")");
        if (w.motion == "free")
            read_free_body(t, w);
        return;
    }
    if (w.motion_law.empty())
        t.missing("motion_law", "a prescribed wall needs motion_law = \"constant_velocity\", "
                                "\"table\" or \"sinusoid\"");
    // Keys that belong to another law than the one chosen.
    const auto only_for = [&](const char* k, const std::string& law)
    {
        if (const toml::node* n = t.get(k); n != nullptr && w.motion_law != law)
            r.fail(n, t.key(k),
                   std::string("'") + k + "' belongs to motion_law = \"" + law + "\", not \"" +
                       w.motion_law + "\"");
    };
    only_for("motion_velocity", "constant_velocity");
    only_for("motion_amplitude", "sinusoid");
    only_for("motion_period", "sinusoid");
    only_for("motion_phase", "sinusoid");
    only_for("motion_table", "table");
    only_for("motion_table_file", "table");
    if (w.motion_law == "table")
        for (const char* k : {"motion_start", "motion_end"})
            if (const toml::node* n = t.get(k))
                r.fail(n, t.key(k),
                       std::string("'") + k +
                           "' does not apply to motion_law = \"table\": its rows "
                           "give the times");
    if (w.motion_law == "constant_velocity" && !w.motion_velocity)
        t.missing("motion_velocity", "motion_law = \"constant_velocity\" needs the velocity " +
                                         layout(r.dims) + " (m/s)");
    if (w.motion_law == "sinusoid" && !w.motion_amplitude)
        t.missing("motion_amplitude",
                  "motion_law = \"sinusoid\" needs the amplitude " + layout(r.dims) + " (m)");
    if (w.motion_law == "sinusoid" && !w.motion_period)
        t.missing("motion_period", "motion_law = \"sinusoid\" needs the period (s, > 0)");
    if (w.motion_end && !(*w.motion_end > w.motion_start))
        r.fail(t.get("motion_end"), t.key("motion_end"),
               "value " + plain_number(*w.motion_end) +
                   " is out of range: must be > motion_start = " + plain_number(w.motion_start) +
                   " (s)");
    if (w.motion_law != "table")
        return;
    const toml::node* n = t.get("motion_table");
    const std::string key = t.key("motion_table");
    const std::size_t width = 1 + static_cast<std::size_t>(r.dims);
    const std::string row_what =
        std::to_string(width) + (r.dims == 3 ? " numbers [t, dx, dy, dz]" : " numbers [t, dx, dz]");
    if (!w.motion_table_file.empty())
    {
        if (n != nullptr)
            r.fail(n, key,
                   "give one of 'motion_table' and 'motion_table_file', found both "
                   "(motion_table_file at line " +
                       std::to_string(r.line_of(t.get("motion_table_file"))) + ")");
        read_motion_table_file(t, w, width, row_what);
        return;
    }
    if (n == nullptr)
        t.missing("motion_table", "motion_law = \"table\" needs rows of " + row_what +
                                      " (or motion_table_file, a CSV file of them)");
    const auto* a = n->as_array();
    if (a == nullptr)
        r.fail(n, key,
               "wrong type: expected an array of rows of " + row_what + ", found " + found(*n));
    if (a->size() < 2)
        r.fail(n, key, "a motion table needs at least 2 rows, found " + std::to_string(a->size()));
    for (std::size_t i = 0; i < a->size(); ++i)
    {
        const std::string row_key = key + "[" + std::to_string(i) + "]";
        const auto* row = a->get(i)->as_array();
        if (row == nullptr || row->size() != width)
            r.fail(a->get(i), row_key,
                   "expected a row of " + row_what + ", found " + found(*a->get(i)));
        std::array<Real, 4> v{0, 0, 0, 0};
        for (std::size_t j = 0; j < width; ++j)
        {
            const auto x = row->get(j)->value<double>();
            if (!x || !std::isfinite(*x))
                r.fail(row->get(j), row_key,
                       "expected finite numbers, found " + found(*row->get(j)));
            v[j] = *x;
        }
        if (i > 0 && !(v[0] > w.motion_table.back()[0]))
            r.fail(a->get(i), row_key,
                   "the table's times must increase strictly: t = " + plain_number(v[0]) +
                       " s follows t = " + plain_number(w.motion_table.back()[0]) + " s");
        if (i == 0 && v[0] < 0)
            r.fail(a->get(i), row_key,
                   "the table's first time must be >= 0, found " + plain_number(v[0]));
        w.motion_table.push_back(v);
    }
}

/// Exactly one of box / polygon (+ extrude in 3D) / mesh (walls only: `mesh` given) of a
/// [[fluid_region]] or [[wall]].
void read_shape(const Table& t, std::optional<BoxSpec>& box, std::optional<PolygonSpec>& polygon,
                std::optional<MeshSpec>* mesh = nullptr)
{
    const Reader& r = t.reader();
    const toml::node* b = t.get("box");
    const toml::node* p = t.get("polygon");
    const toml::node* e = t.get("extrude");
    const toml::node* m = mesh != nullptr ? t.get("mesh") : nullptr;
    if (b != nullptr && p != nullptr)
        r.fail(p, t.key("polygon"),
               "give exactly one of 'box' and 'polygon', found both (box at line " +
                   std::to_string(r.line_of(b)) + ")");
    if (m != nullptr && (b != nullptr || p != nullptr))
        r.fail(m, t.key("mesh"),
               std::string("give exactly one of 'box', 'polygon' and 'mesh', found 'mesh' and ") +
                   (b != nullptr ? "'box'" : "'polygon'") + " (line " +
                   std::to_string(r.line_of(b != nullptr ? b : p)) + ")");
    if (m != nullptr)
    {
        if (e != nullptr)
            r.fail(e, t.key("extrude"), "'extrude' applies only to a 'polygon', not to a 'mesh'");
        *mesh = read_mesh_key(t);
        return;
    }
    if (b == nullptr && p == nullptr)
        t.missing("box", "give exactly one of 'box' = { min = " + layout(r.dims) +
                             ", max = " + layout(r.dims) + " } or 'polygon' = [[x, z], ...]" +
                             (mesh != nullptr ? " or 'mesh' = \"file.stl\" (3D)" : ""));
    if (e != nullptr && r.dims == 2)
        r.fail(e, t.key("extrude"), "'extrude' is only valid in 3D (case.dimensions = 2)");
    if (b != nullptr)
    {
        if (e != nullptr)
            r.fail(e, t.key("extrude"), "'extrude' applies only to a 'polygon', not to a 'box'");
        box = read_box(r, *b, t.key("box"));
        return;
    }
    PolygonSpec poly = read_polygon(r, *p, t.key("polygon"));
    if (r.dims == 3)
    {
        if (e == nullptr)
            r.fail(p, t.key("extrude"),
                   "missing required key: a polygon in 3D needs extrude = { axis = \"y\", from = "
                   "y0, to = y1 } (m)");
        const Table et(r, e, t.key("extrude"), "extrude");
        (void)read_value(et, et.spec("axis"));
        poly.extruded = true;
        poly.extrude_from = read_real(et, "from");
        poly.extrude_to = read_real(et, "to");
        if (!(poly.extrude_from < poly.extrude_to))
            r.fail(et.get("to"), et.key("to"),
                   "value " + repr(*et.get("to")) + " is out of range: must be > " +
                       et.key("from") + " = " + plain_number(poly.extrude_from) + " (m)");
    }
    polygon = std::move(poly);
}

// ---------------------------------------------------------------------------------------------
// Document-level checks.

struct Unknown
{
    long line;
    std::string key;
    std::string message;
    const toml::node* node;
};

/// Collect unknown keys of `t` (schema `schema`), recursing into box / extrude.
void collect_unknown(const Reader& r, const toml::table& t, const std::string& prefix,
                     std::string_view schema, std::vector<Unknown>& out)
{
    const KeyList& keys = schema_keys(schema);
    for (auto&& [k, node] : t)
    {
        const std::string full = prefix + "." + std::string(k.str());
        if (!contains(keys, k.str()))
            out.push_back({r.line_of(&node), full,
                           unknown_key_message(full, k.str(), schema, node.is_table()), &node});
        else if ((k.str() == "box" || k.str() == "extrude") && node.is_table())
            collect_unknown(r, *node.as_table(), full, k.str(), out);
        else if (k.str() == "support" && node.is_array_of_tables())
            for (std::size_t i = 0; i < node.as_array()->size(); ++i)
                collect_unknown(r, *node.as_array()->get(i)->as_table(),
                                full + "[" + std::to_string(i) + "]", "support", out);
    }
}

/// Unknown tables and keys are errors; the first by line is reported.
void check_unknown(const Reader& r, const toml::table& root)
{
    std::vector<Unknown> unknown;
    for (auto&& [k, node] : root)
    {
        const std::string name(k.str());
        if (!contains(top_tables(), name))
        {
            const bool is_table = node.is_table() || node.is_array_of_tables();
            unknown.push_back(
                {r.line_of(&node), name, unknown_key_message(name, name, "", is_table), &node});
            continue;
        }
        if (const auto* t = node.as_table(); t != nullptr && !is_array_section(name))
            collect_unknown(r, *t, name, name, unknown);
        if (const auto* a = node.as_array(); a != nullptr && is_array_section(name))
            for (std::size_t i = 0; i < a->size(); ++i)
                if (const auto* e = a->get(i)->as_table())
                    collect_unknown(r, *e, name + "[" + std::to_string(i) + "]", name, unknown);
    }
    if (unknown.empty())
        return;
    std::stable_sort(unknown.begin(), unknown.end(),
                     [](const Unknown& a, const Unknown& b) { return a.line < b.line; });
    std::string msg = unknown.front().message;
    if (unknown.size() > 1)
        msg += " (and " + std::to_string(unknown.size() - 1) + " more unknown key" +
               (unknown.size() > 2 ? "s" : "") + ")";
    r.fail(unknown.front().node, unknown.front().key, msg);
}

/// A plain [section] (may be absent).
Table section(const Reader& r, const toml::table& root, const std::string& name)
{
    const toml::node* n = root.get(name);
    if (n != nullptr && !n->is_table())
        r.fail(n, name, "wrong type: expected a table [" + name + "], found " + found(*n));
    return Table(r, n, name, name);
}

/// The elements of a [[section]] (empty if absent).
std::vector<Table> array_section(const Reader& r, const toml::table& root, const std::string& name)
{
    std::vector<Table> out;
    const toml::node* n = root.get(name);
    if (n == nullptr)
        return out;
    const auto* a = n->as_array();
    if (a == nullptr)
        r.fail(n, name,
               "wrong type: expected an array of tables [[" + name + "]], found " + found(*n) +
                   (n->is_table() ? " (write [[" + name + "]], not [" + name + "])" : ""));
    for (std::size_t i = 0; i < a->size(); ++i)
        out.emplace_back(r, a->get(i), name + "[" + std::to_string(i) + "]", name);
    return out;
}

SourceRef source_ref(const Table& t)
{
    return {t.reader().file(), t.line(), t.prefix()};
}

/// Names must be unique among their kind.
class UniqueNames
{
public:
    explicit UniqueNames(std::string kind) : kind_(std::move(kind)) {}
    void add(const Table& t, const std::string& name)
    {
        const auto [it, inserted] = seen_.emplace(name, t.prefix());
        if (!inserted)
        {
            const toml::node* n = t.get("name");
            t.reader().fail(n, t.key("name"),
                            "duplicate " + kind_ + " name " + toml_string(name) +
                                " (already used by " + it->second + ")");
        }
    }

private:
    std::string kind_;
    std::map<std::string, std::string> seen_;
};

/// A free wall's keys: an obstacle, exactly one of density and mass, its [[wall.support]]
/// entries (docs/bodies.md).
void read_free_body(const Table& t, WallSpec& w)
{
    const Reader& r = t.reader();
    t.handled("support");
    if (w.side != WallSpec::Side::outside)
        r.fail(t.get("motion"), t.key("motion"),
               "motion = \"free\" needs an obstacle (side = \"outside\"): a container cannot "
               "move freely");
    if (w.remove_at >= 0)
        r.fail(t.get("remove_at"), t.key("remove_at"),
               "remove_at does not apply to a free wall (motion = \"free\")");
    if (w.density && w.mass)
        r.fail(t.get("mass"), t.key("mass"),
               "give one of 'density' and 'mass', found both (density at line " +
                   std::to_string(r.line_of(t.get("density"))) + ")");
    if (!w.density && !w.mass)
        t.missing("density", "motion = \"free\" needs the wall's density (kg/m^3) or mass (kg; "
                             "2D: kg/m)");
    const toml::node* n = t.get("support");
    if (n == nullptr)
        return;
    const auto* a = n->as_array();
    if (a == nullptr || !a->is_array_of_tables())
        r.fail(n, t.key("support"),
               "wrong type: expected an array of tables [[wall.support]], found " + found(*n));
    UniqueNames names("support");
    for (std::size_t i = 0; i < a->size(); ++i)
    {
        const Table st(r, a->get(i), t.key("support") + "[" + std::to_string(i) + "]", "support");
        SupportSpec sp;
        read(st, sp, "name");
        names.add(st, sp.name);
        read_rest(st, sp);
        for (int d = 0; d < r.dims; ++d)
            if (!(sp.min[us(d)] < sp.max[us(d)]))
                r.fail(st.get("max"), st.key("max"),
                       "each component of max must exceed min's (the support's box is empty "
                       "along axis " +
                           std::to_string(d) + ")");
        sp.source = source_ref(st);
        w.supports.push_back(std::move(sp));
    }
}

// ---------------------------------------------------------------------------------------------
// The whole case. Every key is read through its schema entry (type, range, default); the checks
// across keys follow the reads they need. The reads are in the order in which a case with
// several errors reports them.

CaseConfig build_config(const toml::table& root, const std::string& file)
{
    Reader r(file);
    CaseConfig c;
    c.file = file;
    check_unknown(r, root);

    // [case]
    const Table cs = section(r, root, "case");
    read(cs, c, "name");
    read(cs, c, "dimensions");
    r.dims = c.dimensions;
    read(cs, c, "start_time");
    read(cs, c, "end_time");
    c.end_time_source = {file, r.line_of(cs.get("end_time")), "case.end_time"};
    if (!(c.end_time > c.start_time))
        r.fail(cs.get("end_time"), cs.key("end_time"),
               "value " + repr(*cs.get("end_time")) +
                   " is out of range: must be > case.start_time = " + plain_number(c.start_time) +
                   " (s)");

    // [fluid]
    read_rest(section(r, root, "fluid"), c);

    // [particles]
    const Table pa = section(r, root, "particles");
    read(pa, c, "spacing");
    c.spacing_source = {file, r.line_of(pa.get("spacing")), "particles.spacing"};
    // The default h / dp depends on the dimension: the ratio at which the symmetric gradient
    // keeps a body's still-water load and the hydrostatic pressure within 1 % (docs/theory.md,
    // "Kernel").
    read_rest(pa, c);

    // [time]
    const Table tm = section(r, root, "time");
    read(tm, c, "dt");
    read(tm, c, "cfl");
    if (c.dt && c.cfl)
        r.fail(tm.get("cfl"), tm.key("cfl"),
               "give exactly one of 'time.dt' (fixed step) and 'time.cfl' (adaptive step), found "
               "both (dt at line " +
                   std::to_string(r.line_of(tm.get("dt"))) + ")");
    if (!c.dt && !c.cfl)
        tm.missing("dt", "give exactly one of 'time.dt' (fixed step, s, > 0) and 'time.cfl' "
                         "(adaptive step, in (0, 1])");
    if (c.dt && tm.get("max_dt") != nullptr)
        r.fail(tm.get("max_dt"), tm.key("max_dt"),
               "'time.max_dt' caps the adaptive step: only valid with 'time.cfl', not with "
               "'time.dt'");
    read(tm, c, "max_dt");
    read(tm, c, "min_dt");
    if (c.cfl && !(c.min_dt <= c.max_dt))
    {
        if (const toml::node* n = tm.get("min_dt"))
            r.fail(n, tm.key("min_dt"),
                   "value " + repr(*n) + " is out of range: must be <= time.max_dt = " +
                       plain_number(c.max_dt) + " (s)");
        r.fail(tm.get("max_dt"), tm.key("max_dt"),
               "value " + repr(*tm.get("max_dt")) +
                   " is out of range: must be >= time.min_dt = " + plain_number(c.min_dt) + " (s)");
    }
    read_rest(tm, c);

    // [ppe]
    const Table pp = section(r, root, "ppe");
    for (const char* k : {"relaxation", "free_surface_threshold", "tolerance", "max_iterations",
                          "solver", "preconditioner", "amg_reuse_steps", "amg_reuse_slack",
                          "amg_spectral_radius_steps", "matrix_precision", "backend"})
        read(pp, c, k);
    if (c.ppe_backend == "petsc" && !build::petsc_backend())
        r.fail(pp.get("backend"), pp.key("backend"),
               "value \"petsc\" is not available in this binary: it is built without the PETSc "
               "backend; run isph_petsc (built when Debian's petsc-dev is installed, "
               "docs/cluster.md), or use \"builtin\"");
    read_rest(pp, c);

    // [collision], [shifting]
    read_rest(section(r, root, "collision"), c);
    read_rest(section(r, root, "shifting"), c);

    // [boundary]
    const Table bd = section(r, root, "boundary");
    read(bd, c, "slip_ratio");
    read(bd, c, "wall_layers");
    {
        // The layers must fill the kernel support (radius 2 h for both kernels) below the wall
        // surface, or a fluid particle at the wall misses part of its neighbourhood
        // (docs/theory.md, "Set-up: fluid next to walls").
        const int needed = static_cast<int>(std::ceil(2 * c.smoothing_ratio - 1e-9));
        if (c.wall_layers < needed)
        {
            const bool given = bd.get("wall_layers") != nullptr;
            r.fail(given ? bd.get("wall_layers") : pa.get("smoothing_ratio"),
                   given ? bd.key("wall_layers") : pa.key("smoothing_ratio"),
                   "boundary.wall_layers = " + std::to_string(c.wall_layers) +
                       " does not fill the kernel support: with particles.smoothing_ratio = " +
                       plain_number(c.smoothing_ratio) + " the support reaches " +
                       plain_number(2 * c.smoothing_ratio) + " dp into the wall, so " +
                       std::to_string(needed) + " to 8 layers are needed");
        }
    }
    read_rest(bd, c);

    // [[fluid_region]]
    const auto regions = array_section(r, root, "fluid_region");
    if (regions.empty())
        r.fail(root.get("fluid_region"), "fluid_region",
               "missing: at least one [[fluid_region]] (box or polygon) is required");
    for (const auto& t : regions)
    {
        FluidRegionSpec f;
        read_shape(t, f.box, f.polygon);
        read_rest(t, f);
        f.source = source_ref(t);
        c.fluid_regions.push_back(std::move(f));
    }

    // [[wall]]
    const auto walls = array_section(r, root, "wall");
    if (walls.empty())
        r.fail(root.get("wall"), "wall",
               "missing: at least one [[wall]] (e.g. the tank, side = \"inside\") is required");
    UniqueNames wall_names("wall");
    for (const auto& t : walls)
    {
        WallSpec w;
        read(t, w, "name");
        wall_names.add(t, w.name);
        read_shape(t, w.box, w.polygon, &w.mesh);
        read(t, w, "side");
        read(t, w, "open_top");
        if (w.open_top && w.side == WallSpec::Side::outside)
            r.fail(t.get("open_top"), t.key("open_top"),
                   "open_top = true is only valid for a container (side = \"inside\")");
        read_rest(t, w);
        load_mesh(t, w);
        read_motion(t, w);
        w.source = source_ref(t);
        c.walls.push_back(std::move(w));
    }

    // [[gauge]]
    // A gauge's arrival_depth must lie below the height of the geometry (lowest to highest z of
    // the walls and fluid regions), the deepest water the case can hold.
    Real z_lo = inf, z_hi = -inf;
    const auto extend_z =
        [&](const std::optional<BoxSpec>& box, const std::optional<PolygonSpec>& polygon)
    {
        const auto z = static_cast<std::size_t>(c.dimensions - 1);
        if (box)
        {
            z_lo = std::min(z_lo, box->min[z]);
            z_hi = std::max(z_hi, box->max[z]);
        }
        if (polygon)
            for (const auto& v : polygon->vertices)
            {
                z_lo = std::min(z_lo, v[1]);
                z_hi = std::max(z_hi, v[1]);
            }
    };
    for (const auto& f : c.fluid_regions)
        extend_z(f.box, f.polygon);
    for (const auto& w : c.walls)
    {
        extend_z(w.box, w.polygon);
        if (w.mesh)
        {
            z_lo = std::min(z_lo, w.mesh->lo[2]);
            z_hi = std::max(z_hi, w.mesh->hi[2]);
        }
    }
    const Real height = z_hi - z_lo;
    UniqueNames gauge_names("gauge");
    for (const auto& t : array_section(r, root, "gauge"))
    {
        GaugeSpec g;
        read(t, g, "name");
        gauge_names.add(t, g.name);
        read(t, g, "x");
        g.x_line = r.line_of(t.get("x"));
        if (c.dimensions == 3)
        {
            read(t, g, "y");
            g.y_line = r.line_of(t.get("y"));
        }
        else if (t.get("y") != nullptr)
            r.fail(t.get("y"), t.key("y"), "'y' is only valid in 3D (case.dimensions = 2)");
        else
            t.handled("y");
        read(t, g, "arrival_depth", schema::open_interval(0, height),
             "m; the domain's height is " + plain_number(height) + " m");
        read_rest(t, g);
        g.source = source_ref(t);
        c.gauges.push_back(std::move(g));
    }

    // [[probe]]
    UniqueNames probe_names("probe");
    for (const auto& t : array_section(r, root, "probe"))
    {
        ProbeSpec p;
        read(t, p, "name");
        probe_names.add(t, p.name);
        read(t, p, "position");
        p.position_line = r.line_of(t.get("position"));
        read(t, p, "wall");
        if (const toml::node* n = t.get("wall"))
        {
            p.wall_line = r.line_of(n);
            const bool known = std::any_of(c.walls.begin(), c.walls.end(),
                                           [&](const WallSpec& w) { return w.name == p.wall; });
            if (!known)
            {
                std::string names;
                for (const auto& w : c.walls)
                    names += (names.empty() ? "" : ", ") + w.name;
                r.fail(n, t.key("wall"),
                       "no [[wall]] is named '" + p.wall + "': the walls are " + names);
            }
        }
        read_rest(t, p);
        p.source = source_ref(t);
        c.probes.push_back(std::move(p));
    }

    // [measure], [output], [checks]
    read_rest(section(r, root, "measure"), c);
    read_rest(section(r, root, "output"), c);
    read_rest(section(r, root, "checks"), c);
    return c;
}

// ---------------------------------------------------------------------------------------------
// Overrides (--set).

struct KeySegment
{
    std::string name;
    std::optional<std::size_t> index;
};

[[noreturn]] void set_fail(const std::string& spec, const std::string& key, const std::string& msg)
{
    throw InputError("--set", 0, key, msg + " (in --set '" + spec + "')");
}

/// "wall[0].slip_ratio" -> {wall,0} {slip_ratio}; names are [A-Za-z0-9_-]+.
std::vector<KeySegment> split_key(const std::string& key, const std::string& spec)
{
    std::vector<KeySegment> segs;
    std::size_t i = 0;
    const auto bad = [&](const std::string& why)
    {
        set_fail(spec, key,
                 "malformed key: " + why + "; write table.key, wall[N].key or wall.<name>.key");
    };
    const auto name_char = [](char c)
    {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '-';
    };
    while (true)
    {
        KeySegment s;
        while (i < key.size() && name_char(key[i]))
            s.name += key[i++];
        if (s.name.empty())
            bad("empty or invalid name at position " + std::to_string(i + 1));
        if (i < key.size() && key[i] == '[')
        {
            const std::size_t close = key.find(']', i);
            const std::string digits =
                close == std::string::npos ? "" : key.substr(i + 1, close - i - 1);
            if (digits.empty() || digits.size() > 9 ||
                !std::all_of(digits.begin(), digits.end(),
                             [](char c) { return c >= '0' && c <= '9'; }))
                bad("expected [N] with a non-negative integer N");
            s.index = static_cast<std::size_t>(std::stoull(digits));
            i = close + 1;
        }
        segs.push_back(std::move(s));
        if (i == key.size())
            break;
        if (key[i] != '.')
            bad(std::string("unexpected '") + key[i] + "'");
        ++i;
    }
    return segs;
}

/// The value of an override as a one-key TOML table {v = value}; non-TOML text is a string.
toml::table parse_override_value(const std::string& value, const std::string& spec)
{
    const std::string path = std::string(set_marker) + spec;
    try
    {
        toml::table t = toml::parse("v = " + value, std::string_view(path));
        if (t.size() == 1 && t.contains("v"))
            return t;
    }
    catch (const toml::parse_error&)
    {
    }
    return toml::parse("v = " + toml_string(value), std::string_view(path));
}

/// Apply one "dotted.key=value" to the parsed document.
void apply_override(toml::table& root, const std::string& spec)
{
    const std::size_t eq = spec.find('=');
    const auto trim = [](std::string s)
    {
        const auto b = s.find_first_not_of(" \t");
        const auto e = s.find_last_not_of(" \t");
        return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
    };
    if (eq == std::string::npos)
        set_fail(spec, "", "expected key=value, e.g. boundary.slip_ratio=0.8");
    const std::string key = trim(spec.substr(0, eq));
    const std::string value = trim(spec.substr(eq + 1));
    if (key.empty())
        set_fail(spec, "", "expected key=value, e.g. boundary.slip_ratio=0.8");
    const auto segs = split_key(key, spec);
    const KeySegment& s0 = segs[0];
    if (!contains(top_tables(), s0.name))
        set_fail(spec, key, unknown_key_message(s0.name, s0.name, "", true));

    toml::table* tbl = nullptr;
    std::string shown = s0.name;
    std::size_t next = 1;
    if (is_array_section(s0.name))
    {
        toml::array* arr = root[s0.name].as_array();
        const std::size_t count = arr != nullptr ? arr->size() : 0;
        if (s0.index)
        {
            if (*s0.index >= count)
                set_fail(spec, key,
                         "there is no " + s0.name + "[" + std::to_string(*s0.index) +
                             "]: the case has " + std::to_string(count) + " [[" + s0.name +
                             "]] table" + (count == 1 ? "" : "s") + " (indices from 0)");
            tbl = arr->get(*s0.index)->as_table();
            shown = s0.name + "[" + std::to_string(*s0.index) + "]";
        }
        else
        {
            if (segs.size() < 3 || s0.name == "fluid_region" || segs[1].index)
                set_fail(spec, key,
                         "'" + s0.name + "' is an array of tables: address one as " + s0.name +
                             "[N].key (N from 0)" +
                             (s0.name == "fluid_region" ? "" : " or " + s0.name + ".<name>.key"));
            std::string names;
            for (std::size_t i = 0; i < count && tbl == nullptr; ++i)
                if (auto* e = arr->get(i)->as_table())
                {
                    const auto n = (*e)["name"].value<std::string>();
                    if (n && *n == segs[1].name)
                        tbl = e;
                    else if (n)
                        names += (names.empty() ? "" : ", ") + *n;
                }
            if (tbl == nullptr)
                set_fail(spec, key,
                         "there is no [[" + s0.name + "]] named '" + segs[1].name + "'" +
                             (names.empty() ? "" : " (names: " + names + ")"));
            shown = s0.name + "." + segs[1].name;
            next = 2;
        }
        if (tbl == nullptr)
            set_fail(spec, key, "'" + shown + "' is not a table in the case file");
    }
    else
    {
        if (s0.index)
            set_fail(spec, key,
                     "'" + s0.name + "' is a table, not an array of tables: write " + s0.name +
                         ".key");
        toml::node& n = root.insert(s0.name, toml::table{}).first->second;
        tbl = n.as_table();
        if (tbl == nullptr)
            set_fail(spec, key, "'" + s0.name + "' is not a table in the case file");
    }
    if (next >= segs.size())
        set_fail(spec, key,
                 "name a key inside the table, e.g. " + shown + "." + schema_keys(s0.name).front() +
                     "=...");

    std::string schema = s0.name;
    for (; next < segs.size(); ++next)
    {
        const KeySegment& s = segs[next];
        const std::string full = shown + "." + s.name;
        if (!contains(schema_keys(schema), s.name))
            set_fail(spec, key, unknown_key_message(full, s.name, schema, false));
        // A free wall's [[wall.support]] entry: support[N].key or support.<name>.key.
        if (schema == "wall" && s.name == "support" && next + 1 < segs.size())
        {
            toml::node* node = tbl->get("support");
            toml::array* arr = node != nullptr ? node->as_array() : nullptr;
            if (arr == nullptr || !arr->is_array_of_tables())
                set_fail(spec, key, "'" + full + "': the wall has no [[wall.support]] entries");
            toml::table* entry = nullptr;
            if (s.index)
            {
                if (*s.index >= arr->size())
                    set_fail(spec, key,
                             "there is no " + full + "[" + std::to_string(*s.index) +
                                 "]: the wall has " + std::to_string(arr->size()) +
                                 " (indices from 0)");
                entry = arr->get(*s.index)->as_table();
                shown = full + "[" + std::to_string(*s.index) + "]";
            }
            else
            {
                const std::string& wanted = segs[next + 1].name;
                for (std::size_t i = 0; i < arr->size() && entry == nullptr; ++i)
                    if (auto* e = arr->get(i)->as_table();
                        e != nullptr && (*e)["name"].value<std::string>() == wanted)
                        entry = e;
                if (entry == nullptr)
                    set_fail(spec, key, "there is no support named '" + wanted + "' in " + shown);
                shown = full + "." + wanted;
                ++next;
            }
            if (next + 1 >= segs.size())
                set_fail(spec, key, "name a key of the support, e.g. " + shown + ".friction=...");
            tbl = entry;
            schema = "support";
            continue;
        }
        if (s.index)
            set_fail(spec, key,
                     "cannot index into '" + full + "': set the whole value, e.g. " + full +
                         "=[...]");
        if (next + 1 == segs.size())
        {
            toml::table parsed = parse_override_value(value, spec);
            parsed.get("v")->visit([&](auto& v) { tbl->insert_or_assign(s.name, std::move(v)); });
            return;
        }
        if (s.name != "box" && s.name != "extrude")
            set_fail(spec, key, "'" + full + "' is not a table");
        if (tbl->get(s.name) == nullptr) // a new sub-table is marked as coming from --set
            parse_override_value("{}", spec)
                .get("v")
                ->visit([&](auto& v) { tbl->insert(s.name, std::move(v)); });
        toml::node& child = *tbl->get(s.name);
        tbl = child.as_table();
        if (tbl == nullptr)
            set_fail(spec, key, "'" + full + "' is not a table in the case file");
        schema = s.name;
        shown = full;
    }
}

} // namespace

CaseConfig parse_case_string(const std::string& text, const std::string& source_name,
                             const std::vector<std::string>& overrides)
{
    toml::table root;
    try
    {
        root = toml::parse(text, std::string_view(source_name));
    }
    catch (const toml::parse_error& e)
    {
        throw InputError(source_name, static_cast<long>(e.source().begin.line), "",
                         "malformed TOML: " + std::string(e.description()) + " (column " +
                             std::to_string(e.source().begin.column) + ")");
    }
    for (const auto& spec : overrides)
        apply_override(root, spec);
    return build_config(root, source_name);
}

CaseConfig read_case_file(const std::string& path, const std::vector<std::string>& overrides)
{
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(path, 0, "", "cannot read the case file: it is a directory");
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw InputError(path, 0, "",
                         std::string("cannot open the case file: ") + std::strerror(errno));
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad())
        throw InputError(path, 0, "", "cannot read the case file");
    return parse_case_string(text.str(), path, overrides);
}

std::string resolved_case_toml(const CaseConfig& c)
{
    const int d = c.dimensions;
    std::ostringstream os;
    os << "# isph resolved case: every key with the value in effect (defaults filled in).\n";
    const auto line = [&](const schema::Key& k, const Value& v)
    { os << k.key << " = " << schema::toml_text(v, d) << "\n"; };
    // The keys of one table or element in the schema's order, each as its entry says; `custom`
    // writes the keys whose condition depends on other keys (Resolved::by_code).
    const auto write_keys = [&](std::string_view table, const auto& object, const auto& custom)
    {
        using Object = std::decay_t<decltype(object)>;
        for (const bool last : {false, true})
            for (const schema::Key* k : schema::keys_of(table))
            {
                if (k->written_last != last)
                    continue;
                if (k->resolved == schema::Resolved::by_code)
                {
                    custom(*k);
                    continue;
                }
                if (k->bind.owner != schema::owner_of<Object>())
                    throw std::logic_error("case schema: " + std::string(table) + "." +
                                           std::string(k->key) + " has no member to write");
                const Value v = k->bind.get(&object);
                bool written = true;
                if (k->resolved == schema::Resolved::if_set)
                {
                    const auto* s = std::get_if<std::string>(&v);
                    written = !std::holds_alternative<std::monostate>(v) && !(s && s->empty());
                }
                else if (k->resolved == schema::Resolved::unless_default)
                    written = v != k->def.in(d);
                if (written)
                    line(*k, v);
                else if (!k->note.empty())
                    os << "# " << k->key << ": " << k->note << "\n";
            }
    };
    const auto unknown = [](const schema::Key& k)
    {
        throw std::logic_error("case schema: no code writes " + std::string(k.table) + "." +
                               std::string(k.key));
    };
    // box / polygon / extrude lines of a shape.
    const auto shape = [&](const schema::Key& k, const std::optional<BoxSpec>& box,
                           const std::optional<PolygonSpec>& polygon)
    {
        if (k.key == "box")
        {
            if (box)
                os << "box = { min = " << schema::toml_text(box->min, d)
                   << ", max = " << schema::toml_text(box->max, d) << " }\n";
        }
        else if (k.key == "polygon")
        {
            if (polygon)
            {
                os << "polygon = [";
                for (std::size_t i = 0; i < polygon->vertices.size(); ++i)
                    os << (i == 0 ? "" : ", ") << "[" << toml_real(polygon->vertices[i][0]) << ", "
                       << toml_real(polygon->vertices[i][1]) << "]";
                os << "]\n";
            }
        }
        else if (k.key == "extrude")
        {
            if (polygon && polygon->extruded)
                os << "extrude = { axis = \"y\", from = " << toml_real(polygon->extrude_from)
                   << ", to = " << toml_real(polygon->extrude_to) << " }\n";
        }
        else
            return false;
        return true;
    };
    const auto config_key = [&](const schema::Key& k)
    {
        const auto put = [&] { line(k, k.bind.get(&c)); };
        if (k.table == "particles") // the perturbation only when one is asked for
        {
            if (c.position_jitter > 0 || c.velocity_jitter > 0)
                put();
        }
        else if (k.key == "max_dt") // only with the adaptive step
        {
            if (c.cfl)
                put();
        }
        else if (k.key == "matrix_precision")
        {
            if (c.matrix_precision != "double")
                put();
        }
        else if (k.key == "front_min_depth")
        {
            if (c.front_min_depth > 0)
                put();
            else
                os << "# front_min_depth = " << toml_real(2 * c.spacing)
                   << " (2 * particles.spacing)\n";
        }
        else
            unknown(k);
    };

    for (const auto& table : schema::tables())
    {
        const std::string name(table.name);
        if (table.kind == schema::TableSpec::Kind::sub)
            continue;
        if (name == "fluid_region")
            for (const auto& f : c.fluid_regions)
            {
                os << "\n[[fluid_region]]\n";
                write_keys(name, f,
                           [&](const schema::Key& k)
                           {
                               if (!shape(k, f.box, f.polygon))
                                   unknown(k);
                           });
            }
        else if (name == "wall")
            for (const auto& w : c.walls)
            {
                os << "\n[[wall]]\n";
                write_keys(name, w,
                           [&](const schema::Key& k)
                           {
                               if (shape(k, w.box, w.polygon))
                                   return;
                               if (k.key == "mesh")
                               {
                                   if (w.mesh)
                                       os << "mesh = " << schema::toml_string(w.mesh->file)
                                          << "\n# mesh: " << fmt::format("{:016x}", w.mesh->hash)
                                          << " (FNV-1a of the file's bytes)\n";
                                   return;
                               }
                               if (k.key.starts_with("mesh_"))
                               {
                                   if (w.mesh)
                                       line(k, k.bind.get(&w));
                                   return;
                               }
                               if (k.key == "open_top") // containers only
                               {
                                   if (w.side == WallSpec::Side::inside)
                                       line(k, w.open_top);
                               }
                               else if (k.key == "motion_table_file")
                               {
                                   if (!w.motion_table_file.empty())
                                       os << "# motion_table_file: "
                                          << schema::toml_string(w.motion_table_file)
                                          << " (its rows in motion_table)\n";
                               }
                               else if (k.key == "motion_table")
                               {
                                   if (w.motion_table.empty())
                                       return;
                                   os << "motion_table = [";
                                   for (std::size_t i = 0; i < w.motion_table.size(); ++i)
                                   {
                                       os << (i == 0 ? "[" : ", [");
                                       for (int j = 0; j <= d; ++j)
                                           os << (j == 0 ? "" : ", ")
                                              << toml_real(w.motion_table[i][us(j)]);
                                       os << "]";
                                   }
                                   os << "]\n";
                               }
                               else if (k.key == "slip_ratio")
                               {
                                   if (w.slip_ratio >= 0)
                                       line(k, w.slip_ratio);
                                   else
                                       os << "# slip_ratio = " << toml_real(c.slip_ratio)
                                          << " (boundary.slip_ratio)\n";
                               }
                               else if (k.key != "support") // written after the wall's keys
                                   unknown(k);
                           });
                for (const auto& sp : w.supports)
                {
                    os << "\n[[wall.support]]\n";
                    write_keys("support", sp, unknown);
                }
            }
        else if (name == "gauge")
            for (const auto& g : c.gauges)
            {
                os << "\n[[gauge]]\n";
                write_keys(name, g,
                           [&](const schema::Key& k)
                           {
                               if (k.key != "y")
                                   unknown(k);
                               if (d == 3)
                                   line(k, g.y);
                           });
            }
        else if (name == "probe")
            for (const auto& p : c.probes)
            {
                os << "\n[[probe]]\n";
                write_keys(name, p, unknown);
            }
        else
        {
            if (table.written_unless_default)
            {
                const auto changed = [&](const schema::Key* k)
                { return k->bind.get(&c) != k->def.in(d); };
                const auto& ks = schema::keys_of(name);
                if (std::none_of(ks.begin(), ks.end(), changed))
                    continue;
            }
            os << "\n[" << name << "]\n";
            write_keys(name, c, config_key);
        }
    }
    return os.str();
}

namespace
{
/// FNV-1a 64-bit hash of a text, as 16 hex digits.
std::string fnv1a_hex(const std::string& text)
{
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char ch : text)
    {
        h ^= static_cast<unsigned char>(ch);
        h *= 0x100000001b3ULL;
    }
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}
} // namespace

std::string restart_hash(const CaseConfig& config)
{
    return fnv1a_hex(restart_case_toml(config));
}

std::string restart_case_toml(const CaseConfig& config)
{
    // The keys a restart may change (docs/running.md) are neutralised before hashing.
    CaseConfig c = config;
    c.end_time = 0;
    c.vtk_interval = 0;
    c.write_markers = false;
    c.checkpoint_interval = 0;
    c.checkpoint_wall_interval = 0;
    c.checkpoint_keep = 0;
    // Recovery from an abort (docs/running.md): a smaller time step, more PPE iterations or
    // other check limits may be given on a restart. Such a run is valid, not bit-identical to
    // a straight run with the old values (which would have aborted).
    c.dt.reset();
    c.cfl.reset();
    c.max_dt = 0;
    c.min_dt = 0;
    c.max_iterations = 0;
    // The AMG hierarchy's reuse changes the pressure only within the solver's tolerance.
    c.amg_reuse_steps = CaseConfig{}.amg_reuse_steps;
    c.amg_reuse_slack = CaseConfig{}.amg_reuse_slack;
    c.amg_spectral_radius_steps = CaseConfig{}.amg_spectral_radius_steps;
    // So does the solver's backend (a run may continue on a cluster with PETSc).
    c.ppe_backend = CaseConfig{}.ppe_backend;
    c.petsc_ksp = CaseConfig{}.petsc_ksp;
    c.petsc_pc = CaseConfig{}.petsc_pc;
    c.petsc_options = CaseConfig{}.petsc_options;
    c.max_speed = 0;
    c.max_density_ratio = 0;
    c.file.clear();
    return resolved_case_toml(c);
}

namespace
{
/// "section.key" -> value of each key line of a resolved-case text, in order of appearance.
std::vector<std::pair<std::string, std::string>> key_values(const std::string& text)
{
    std::vector<std::pair<std::string, std::string>> out;
    std::map<std::string, int> table_count;
    std::string section;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line))
    {
        const auto first = line.find_first_not_of(" \t");
        if (first == std::string::npos || line[first] == '#')
            continue;
        if (line.compare(first, 2, "[[") == 0)
        {
            const auto name = line.substr(first + 2, line.find("]]") - first - 2);
            section = name + "[" + std::to_string(table_count[name]++) + "]";
            continue;
        }
        if (line[first] == '[')
        {
            section = line.substr(first + 1, line.find(']') - first - 1);
            continue;
        }
        const auto eq = line.find(" = ");
        if (eq == std::string::npos)
            continue;
        out.emplace_back(section + "." + line.substr(first, eq - first), line.substr(eq + 3));
    }
    return out;
}
} // namespace

std::vector<std::string> differing_keys(const std::string& before, const std::string& after)
{
    const auto a = key_values(before);
    const auto b = key_values(after);
    const std::map<std::string, std::string> bm(b.begin(), b.end());
    const std::map<std::string, std::string> am(a.begin(), a.end());
    std::vector<std::string> out;
    for (const auto& [key, value] : a)
    {
        const auto it = bm.find(key);
        if (it == bm.end())
            out.push_back(key + ": " + value + " -> (absent)");
        else if (it->second != value)
            out.push_back(key + ": " + value + " -> " + it->second);
    }
    for (const auto& [key, value] : b)
        if (!am.count(key))
            out.push_back(key + ": (absent) -> " + value);
    return out;
}

std::string case_hash(const CaseConfig& config)
{
    return fnv1a_hex(resolved_case_toml(config));
}

} // namespace isph::io
