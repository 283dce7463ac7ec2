// io: read a TOML case file into a validated CaseConfig; write the resolved case back.
// The format is documented key by key in docs/case-format.md.
#ifndef TOML_HEADER_ONLY
#define TOML_HEADER_ONLY 0 // Debian ships toml++ compiled: link with -ltomlplusplus
#endif

#include "isph/io/case_file.hpp"

#include "isph/core/error.hpp"
#include "isph/geometry/shape.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace isph::io
{
namespace
{

constexpr Real inf = std::numeric_limits<Real>::infinity();

/// Source path given to values parsed from --set; the override text follows it.
constexpr std::string_view set_marker = "--set ";

// ---------------------------------------------------------------------------------------------
// Schema: the valid keys of every table.

using KeyList = std::vector<std::string>;

/// Top-level tables, in the order of the documentation and of the resolved case.
const KeyList& top_tables()
{
    static const KeyList keys{"case",     "fluid",     "particles", "time",         "ppe",
                              "shifting", "collision", "boundary",  "fluid_region", "wall",
                              "gauge",    "probe",     "measure",   "output",       "checks"};
    return keys;
}

/// True for the tables written [[name]] (arrays of tables).
bool is_array_section(std::string_view name)
{
    return name == "fluid_region" || name == "wall" || name == "gauge" || name == "probe";
}

/// Valid keys of a top-level table or of the sub-tables "box" and "extrude".
const KeyList& schema_keys(std::string_view table)
{
    static const std::map<std::string, KeyList, std::less<>> schema{
        {"case", {"name", "dimensions", "start_time", "end_time"}},
        {"fluid", {"density", "kinematic_viscosity", "gravity", "smagorinsky_constant"}},
        {"particles",
         {"spacing", "smoothing_ratio", "kernel", "position_jitter", "velocity_jitter",
          "jitter_seed"}},
        {"time", {"dt", "cfl", "max_dt", "min_dt", "viscous_number"}},
        {"ppe",
         {"relaxation", "free_surface_threshold", "tolerance", "max_iterations", "solver",
          "preconditioner", "pressure_gradient", "clamp_negative_pressure", "wall_free_surface",
          "gradient_reference_density", "consistent_laplacian", "relaxation_full_support",
          "amg_reuse_steps", "amg_reuse_slack", "matrix_precision", "free_surface_divergence",
          "free_surface_condition", "free_surface_offset"}},
        {"shifting", {"enabled", "coefficient", "max_shift"}},
        {"collision", {"distance"}},
        {"boundary", {"slip_ratio", "wall_layers", "wall_guard"}},
        {"fluid_region", {"box", "polygon", "extrude", "velocity"}},
        {"wall",
         {"name", "box", "polygon", "extrude", "side", "open_top", "slip_ratio", "measure_force",
          "moment_point", "remove_at"}},
        {"gauge", {"name", "x", "y", "arrival_depth"}},
        {"probe", {"name", "position", "wall"}},
        {"measure",
         {"filter_cutoff_hz", "filter_order", "front_min_depth", "front_origin_x", "force_method"}},
        {"output",
         {"vtk_interval", "series_interval", "write_markers", "checkpoint_interval",
          "checkpoint_wall_interval", "checkpoint_keep"}},
        {"checks", {"max_speed", "max_density_ratio"}},
        {"box", {"min", "max"}},
        {"extrude", {"axis", "from", "to"}},
    };
    return schema.find(table)->second;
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

/// Shortest text that reads back to the same double, always a TOML float.
std::string toml_real(Real v)
{
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general);
    std::string s(buf, res.ptr);
    if (s.find_first_of(".eEn") == std::string::npos)
        s += ".0";
    return s;
}

/// A number for messages: integers without a decimal point.
std::string plain_number(Real v)
{
    if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15)
        return std::to_string(static_cast<long long>(v));
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general);
    return std::string(buf, res.ptr);
}

/// A TOML basic string literal.
std::string toml_string(std::string_view s)
{
    std::string out = "\"";
    for (const char c : s)
    {
        switch (c)
        {
        case '"':
            out += "\\\"";
            break;
        case '\\':
            out += "\\\\";
            break;
        case '\n':
            out += "\\n";
            break;
        case '\t':
            out += "\\t";
            break;
        case '\r':
            out += "\\r";
            break;
        default:
            if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
            {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
                out += buf;
            }
            else
                out += c;
        }
    }
    return out + "\"";
}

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
// Ranges.

/// An interval of valid values, for checks and messages.
struct Range
{
    Real lo = -inf;
    Real hi = inf;
    bool lo_open = false;
    bool hi_open = false;

    bool is_any() const { return lo == -inf && hi == inf; }
    bool contains(Real v) const
    {
        return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    }
    /// "must be > 0", "must be in [0, 1]", ...
    std::string text() const
    {
        if (lo == -inf && hi == inf)
            return "must be a finite number";
        if (hi == inf)
            return std::string("must be ") + (lo_open ? "> " : ">= ") + plain_number(lo);
        if (lo == -inf)
            return std::string("must be ") + (hi_open ? "< " : "<= ") + plain_number(hi);
        return std::string("must be in ") + (lo_open ? "(" : "[") + plain_number(lo) + ", " +
               plain_number(hi) + (hi_open ? ")" : "]");
    }
};

Range any_number()
{
    return {};
}
Range above(Real lo)
{
    return {lo, inf, true, false};
}
Range at_least(Real lo)
{
    return {lo, inf, false, false};
}
Range closed(Real lo, Real hi)
{
    return {lo, hi, false, false};
}
Range left_open(Real lo, Real hi)
{
    return {lo, hi, true, false};
}
Range right_open(Real lo, Real hi)
{
    return {lo, hi, false, true};
}
Range open_interval(Real lo, Real hi)
{
    return {lo, hi, true, true};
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
    Table(const Reader& r, const toml::node* node, std::string prefix)
        : r_(r), node_(node), prefix_(std::move(prefix))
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

private:
    const Reader& r_;
    const toml::node* node_ = nullptr;
    const toml::table* table_ = nullptr;
    std::string prefix_;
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

std::optional<Real> opt_real(const Table& t, std::string_view k, const Range& range,
                             std::string_view unit)
{
    const toml::node* n = t.get(k);
    if (n == nullptr)
        return std::nullopt;
    const Real v = to_real(t.reader(), *n, t.key(k));
    if (!range.contains(v))
        t.reader().fail(n, t.key(k),
                        "value " + repr(*n) + " is out of range: " + range.text() +
                            unit_suffix(unit));
    return v;
}

Real real(const Table& t, std::string_view k, const Range& range, std::string_view unit, Real def)
{
    return opt_real(t, k, range, unit).value_or(def);
}

Real req_real(const Table& t, std::string_view k, const Range& range, std::string_view unit)
{
    if (auto v = opt_real(t, k, range, unit))
        return *v;
    t.missing(k, range.is_any() ? "a number" + unit_suffix(unit)
                                : "a number that " + range.text() + unit_suffix(unit));
}

int integer(const Table& t, std::string_view k, long long lo, long long hi, int def)
{
    const toml::node* n = t.get(k);
    if (n == nullptr)
        return def;
    const long long v = to_int(t.reader(), *n, t.key(k));
    if (v < lo || v > hi)
        t.reader().fail(n, t.key(k),
                        "value " + repr(*n) + " is out of range: must be an integer in [" +
                            std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
}

bool boolean(const Table& t, std::string_view k, bool def)
{
    const toml::node* n = t.get(k);
    return n == nullptr ? def : to_bool(t.reader(), *n, t.key(k));
}

/// One of `choices`; required when `def` is empty.
std::string choice(const Table& t, std::string_view k, const KeyList& choices,
                   std::optional<std::string> def)
{
    std::string quoted;
    for (const auto& c : choices)
        quoted += (quoted.empty() ? "" : " | ") + toml_string(c);
    const toml::node* n = t.get(k);
    if (n == nullptr)
    {
        if (def)
            return *def;
        t.missing(k, "one of " + quoted);
    }
    std::string v = to_string(t.reader(), *n, t.key(k));
    if (!contains(choices, v))
    {
        std::string msg = "value " + repr(*n) + " is not valid: must be one of " + quoted;
        if (auto s = nearest(v, choices))
            msg += " — did you mean '" + *s + "'?";
        t.reader().fail(n, t.key(k), msg);
    }
    return v;
}

/// A name of [A-Za-z0-9_-]+.
std::string name(const Table& t, std::string_view k)
{
    const toml::node* n = t.get(k);
    if (n == nullptr)
        t.missing(k, "a string of letters, digits, '_' and '-'");
    std::string v = to_string(t.reader(), *n, t.key(k));
    const bool ok =
        !v.empty() && std::all_of(v.begin(), v.end(),
                                  [](char c)
                                  {
                                      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                                             (c >= '0' && c <= '9') || c == '_' || c == '-';
                                  });
    if (!ok)
        t.reader().fail(n, t.key(k),
                        "value " + repr(*n) +
                            " is not a valid name: use only letters, digits, '_' and '-'");
    return v;
}

std::optional<std::array<Real, 3>> opt_point(const Table& t, std::string_view k)
{
    const toml::node* n = t.get(k);
    if (n == nullptr)
        return std::nullopt;
    return to_vec(t.reader(), *n, t.key(k), static_cast<std::size_t>(t.reader().dims),
                  point_what(t.reader().dims));
}

std::array<Real, 3> req_point(const Table& t, std::string_view k)
{
    if (auto p = opt_point(t, k))
        return *p;
    t.missing(k, "an array of " + point_what(t.reader().dims));
}

// ---------------------------------------------------------------------------------------------
// Shapes.

BoxSpec read_box(const Reader& r, const toml::node& n, const std::string& key)
{
    const Table t(r, &n, key);
    BoxSpec box;
    box.min = req_point(t, "min");
    box.max = req_point(t, "max");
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

/// Exactly one of box / polygon (+ extrude in 3D) of a [[fluid_region]] or [[wall]].
void read_shape(const Table& t, std::optional<BoxSpec>& box, std::optional<PolygonSpec>& polygon)
{
    const Reader& r = t.reader();
    const toml::node* b = t.get("box");
    const toml::node* p = t.get("polygon");
    const toml::node* e = t.get("extrude");
    if (b != nullptr && p != nullptr)
        r.fail(p, t.key("polygon"),
               "give exactly one of 'box' and 'polygon', found both (box at line " +
                   std::to_string(r.line_of(b)) + ")");
    if (b == nullptr && p == nullptr)
        t.missing("box", "give exactly one of 'box' = { min = " + layout(r.dims) +
                             ", max = " + layout(r.dims) + " } or 'polygon' = [[x, z], ...]");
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
        const Table et(r, e, t.key("extrude"));
        choice(et, "axis", {"y"}, std::string("y"));
        poly.extruded = true;
        poly.extrude_from = req_real(et, "from", any_number(), "m");
        poly.extrude_to = req_real(et, "to", any_number(), "m");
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
    return Table(r, n, name);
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
        out.emplace_back(r, a->get(i), name + "[" + std::to_string(i) + "]");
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

// ---------------------------------------------------------------------------------------------
// The whole case.

CaseConfig build_config(const toml::table& root, const std::string& file)
{
    Reader r(file);
    CaseConfig c;
    c.file = file;
    check_unknown(r, root);

    // [case]
    const Table cs = section(r, root, "case");
    c.name = name(cs, "name");
    {
        const toml::node* n = cs.get("dimensions");
        if (n == nullptr)
            cs.missing("dimensions", "2 or 3");
        const long long d = to_int(r, *n, cs.key("dimensions"));
        if (d != 2 && d != 3)
            r.fail(n, cs.key("dimensions"), "value " + repr(*n) + " is not valid: must be 2 or 3");
        c.dimensions = static_cast<int>(d);
        r.dims = c.dimensions;
    }
    c.start_time = real(cs, "start_time", at_least(0), "s", 0.0);
    c.end_time = req_real(cs, "end_time", any_number(), "s");
    c.end_time_source = {file, r.line_of(cs.get("end_time")), "case.end_time"};
    if (!(c.end_time > c.start_time))
        r.fail(cs.get("end_time"), cs.key("end_time"),
               "value " + repr(*cs.get("end_time")) +
                   " is out of range: must be > case.start_time = " + plain_number(c.start_time) +
                   " (s)");

    // [fluid]
    const Table fl = section(r, root, "fluid");
    c.density = real(fl, "density", left_open(0, 1e5), "kg/m^3", 1000.0);
    c.kinematic_viscosity = real(fl, "kinematic_viscosity", closed(0, 1), "m^2/s", 1e-6);
    if (auto g = opt_point(fl, "gravity"))
        c.gravity = *g;
    else
        c.gravity =
            c.dimensions == 3 ? std::array<Real, 3>{0, 0, -9.81} : std::array<Real, 3>{0, -9.81, 0};
    c.smagorinsky_constant = real(fl, "smagorinsky_constant", closed(0, 0.5), "", 0.0);

    // [particles]
    const Table pa = section(r, root, "particles");
    c.spacing = req_real(pa, "spacing", above(0), "m");
    c.spacing_source = {file, r.line_of(pa.get("spacing")), "particles.spacing"};
    // Default h / dp by dimension: the ratio at which the symmetric gradient keeps a body's
    // still-water load and the hydrostatic pressure within 1 % (docs/theory.md, "Kernel").
    c.smoothing_ratio = real(pa, "smoothing_ratio", closed(1.0, 2.5), "h / spacing",
                             default_smoothing_ratio(c.dimensions));
    c.kernel = choice(pa, "kernel", {"wendland_c2", "cubic_spline"}, CaseConfig{}.kernel);
    c.position_jitter = real(pa, "position_jitter", closed(0, 0.1), "dp", 0.0);
    c.velocity_jitter = real(pa, "velocity_jitter", closed(0, 10), "m/s", 0.0);
    c.jitter_seed = integer(pa, "jitter_seed", 0, 2147483647, 1);

    // [time]
    const Table tm = section(r, root, "time");
    c.dt = opt_real(tm, "dt", above(0), "s");
    c.cfl = opt_real(tm, "cfl", left_open(0, 1), "");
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
    c.max_dt = real(tm, "max_dt", above(0), "s", 1e-3);
    c.min_dt = real(tm, "min_dt", above(0), "s", 1e-7);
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
    c.viscous_number = real(tm, "viscous_number", left_open(0, 0.5), "", 0.125);

    // [ppe]
    const Table pp = section(r, root, "ppe");
    c.relaxation = real(pp, "relaxation", closed(0, 1), "", 0.05);
    c.free_surface_threshold = real(pp, "free_surface_threshold", open_interval(0, 1), "", 0.95);
    c.tolerance = real(pp, "tolerance", left_open(0, 1e-2), "", 1e-8);
    c.max_iterations = integer(pp, "max_iterations", 1, 1000000, 2000);
    c.solver = choice(pp, "solver", {"bicgstab", "gmres"}, std::string("bicgstab"));
    c.preconditioner =
        choice(pp, "preconditioner", {"none", "jacobi", "ilu0", "amg"}, std::string("amg"));
    c.amg_reuse_steps = integer(pp, "amg_reuse_steps", 1, 100, CaseConfig{}.amg_reuse_steps);
    c.amg_reuse_slack = integer(pp, "amg_reuse_slack", 0, 1000, CaseConfig{}.amg_reuse_slack);
    c.matrix_precision =
        choice(pp, "matrix_precision", {"single", "double"}, std::string("single"));
    c.pressure_gradient =
        choice(pp, "pressure_gradient", {"corrected", "hybrid", "symmetric", "difference"},
               std::string("symmetric"));
    c.clamp_negative_pressure = boolean(pp, "clamp_negative_pressure", true);
    c.wall_free_surface = boolean(pp, "wall_free_surface", true);
    c.gradient_reference_density = boolean(pp, "gradient_reference_density", true);
    c.consistent_laplacian = boolean(pp, "consistent_laplacian", true);
    c.relaxation_full_support =
        boolean(pp, "relaxation_full_support", CaseConfig{}.relaxation_full_support);
    c.free_surface_divergence = real(pp, "free_surface_divergence", right_open(0, 1), "",
                                     CaseConfig{}.free_surface_divergence);
    c.free_surface_condition =
        choice(pp, "free_surface_condition", {"physical", "particle"}, std::string("physical"));
    c.free_surface_offset =
        real(pp, "free_surface_offset", left_open(0, 1), "dp", CaseConfig{}.free_surface_offset);

    // [collision]
    const Table co = section(r, root, "collision");
    c.collision_distance = real(co, "distance", right_open(0, 1), "dp", 0.0);

    // [shifting]
    const Table sh = section(r, root, "shifting");
    c.shifting = boolean(sh, "enabled", false);
    c.shifting_coefficient = real(sh, "coefficient", left_open(0, 10), "", 2.0);
    c.shifting_max = real(sh, "max_shift", left_open(0, 0.5), "dp", 0.1);

    // [boundary]
    const Table bd = section(r, root, "boundary");
    c.slip_ratio = real(bd, "slip_ratio", closed(0, 1), "", 0.8);
    c.wall_layers = integer(bd, "wall_layers", 1, 8, 3);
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
    c.wall_guard = real(bd, "wall_guard", closed(0, 0.5), "dp", CaseConfig{}.wall_guard);

    // [[fluid_region]]
    const auto regions = array_section(r, root, "fluid_region");
    if (regions.empty())
        r.fail(root.get("fluid_region"), "fluid_region",
               "missing: at least one [[fluid_region]] (box or polygon) is required");
    for (const auto& t : regions)
    {
        FluidRegionSpec f;
        read_shape(t, f.box, f.polygon);
        if (auto v = opt_point(t, "velocity"))
            f.velocity = *v;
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
        w.name = name(t, "name");
        wall_names.add(t, w.name);
        read_shape(t, w.box, w.polygon);
        w.side = choice(t, "side", {"inside", "outside"}, std::nullopt) == "inside"
                     ? WallSpec::Side::inside
                     : WallSpec::Side::outside;
        w.open_top = boolean(t, "open_top", false);
        if (w.open_top && w.side == WallSpec::Side::outside)
            r.fail(t.get("open_top"), t.key("open_top"),
                   "open_top = true is only valid for a container (side = \"inside\")");
        w.slip_ratio = real(t, "slip_ratio", closed(0, 1), "", -1.0);
        w.measure_force = boolean(t, "measure_force", false);
        w.moment_point = opt_point(t, "moment_point");
        w.remove_at = real(t, "remove_at", at_least(0), "s", -1.0);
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
        extend_z(w.box, w.polygon);
    const Real height = z_hi - z_lo;
    UniqueNames gauge_names("gauge");
    for (const auto& t : array_section(r, root, "gauge"))
    {
        GaugeSpec g;
        g.name = name(t, "name");
        gauge_names.add(t, g.name);
        g.x = req_real(t, "x", any_number(), "m");
        g.x_line = r.line_of(t.get("x"));
        if (c.dimensions == 3)
        {
            g.y = req_real(t, "y", any_number(), "m");
            g.y_line = r.line_of(t.get("y"));
        }
        else if (t.get("y") != nullptr)
            r.fail(t.get("y"), t.key("y"), "'y' is only valid in 3D (case.dimensions = 2)");
        g.arrival_depth = real(t, "arrival_depth", open_interval(0, height),
                               "m; the domain's height is " + plain_number(height) + " m",
                               GaugeSpec{}.arrival_depth);
        g.source = source_ref(t);
        c.gauges.push_back(std::move(g));
    }

    // [[probe]]
    UniqueNames probe_names("probe");
    for (const auto& t : array_section(r, root, "probe"))
    {
        ProbeSpec p;
        p.name = name(t, "name");
        probe_names.add(t, p.name);
        p.position = req_point(t, "position");
        p.position_line = r.line_of(t.get("position"));
        if (const toml::node* n = t.get("wall"))
        {
            p.wall = name(t, "wall");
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
        p.source = source_ref(t);
        c.probes.push_back(std::move(p));
    }

    // [measure]
    const Table ms = section(r, root, "measure");
    c.filter_cutoff_hz = real(ms, "filter_cutoff_hz", left_open(0, 1e4), "Hz", 15.0);
    c.filter_order = integer(ms, "filter_order", 1, 8, 2);
    c.front_min_depth = real(ms, "front_min_depth", above(0), "m", -1.0);
    c.front_origin_x = opt_real(ms, "front_origin_x", any_number(), "m");
    c.force_method = choice(ms, "force_method", {"surface", "pairs"}, CaseConfig{}.force_method);

    // [output]
    const Table out = section(r, root, "output");
    c.vtk_interval = real(out, "vtk_interval", at_least(0), "s", 0.02);
    c.series_interval = real(out, "series_interval", above(0), "s", 1e-3);
    c.write_markers = boolean(out, "write_markers", false);
    c.checkpoint_interval = real(out, "checkpoint_interval", at_least(0), "s", 0.0);
    c.checkpoint_wall_interval = real(out, "checkpoint_wall_interval", at_least(0), "s", 0.0);
    c.checkpoint_keep = integer(out, "checkpoint_keep", 0, 1000000, 3);

    // [checks]
    const Table ck = section(r, root, "checks");
    c.max_speed = real(ck, "max_speed", at_least(0), "m/s", 0.0);
    // 3, not lower: density summation at a fluid particle pressed into a concave wall corner
    // reaches 1.53 rho_0 in a healthy run (the flume's girder corner at t = 3.8 s).
    c.max_density_ratio = real(ck, "max_density_ratio", left_open(1, 100), "", 3.0);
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

// ---------------------------------------------------------------------------------------------
// Resolved case.

std::string point_str(const std::array<Real, 3>& p, int dims)
{
    // fmt rather than operator+ chains: GCC 12 reports a false -Wrestrict in those.
    if (dims == 3)
        return fmt::format("[{}, {}, {}]", toml_real(p[0]), toml_real(p[1]), toml_real(p[2]));
    return fmt::format("[{}, {}]", toml_real(p[0]), toml_real(p[1]));
}

/// box / polygon / extrude lines of a shape.
void write_shape(std::ostringstream& os, const std::optional<BoxSpec>& box,
                 const std::optional<PolygonSpec>& polygon, int dims)
{
    if (box)
        os << "box = { min = " << point_str(box->min, dims)
           << ", max = " << point_str(box->max, dims) << " }\n";
    if (polygon)
    {
        os << "polygon = [";
        for (std::size_t i = 0; i < polygon->vertices.size(); ++i)
            os << (i == 0 ? "" : ", ") << "[" << toml_real(polygon->vertices[i][0]) << ", "
               << toml_real(polygon->vertices[i][1]) << "]";
        os << "]\n";
        if (polygon->extruded)
            os << "extrude = { axis = \"y\", from = " << toml_real(polygon->extrude_from)
               << ", to = " << toml_real(polygon->extrude_to) << " }\n";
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
    os << "\n[case]\n"
       << "name = " << toml_string(c.name) << "\n"
       << "dimensions = " << d << "\n"
       << "start_time = " << toml_real(c.start_time) << "\n"
       << "end_time = " << toml_real(c.end_time) << "\n";
    os << "\n[fluid]\n"
       << "density = " << toml_real(c.density) << "\n"
       << "kinematic_viscosity = " << toml_real(c.kinematic_viscosity) << "\n"
       << "gravity = " << point_str(c.gravity, d) << "\n"
       << "smagorinsky_constant = " << toml_real(c.smagorinsky_constant) << "\n";
    os << "\n[particles]\n"
       << "spacing = " << toml_real(c.spacing) << "\n"
       << "smoothing_ratio = " << toml_real(c.smoothing_ratio) << "\n"
       << "kernel = " << toml_string(c.kernel) << "\n";
    // The perturbation only when one is asked for (a case without one hashes as before).
    if (c.position_jitter > 0 || c.velocity_jitter > 0)
        os << "position_jitter = " << toml_real(c.position_jitter) << "\n"
           << "velocity_jitter = " << toml_real(c.velocity_jitter) << "\n"
           << "jitter_seed = " << c.jitter_seed << "\n";
    os << "\n[time]\n";
    if (c.dt)
        os << "dt = " << toml_real(*c.dt) << "\n";
    if (c.cfl)
        os << "cfl = " << toml_real(*c.cfl) << "\n"
           << "max_dt = " << toml_real(c.max_dt) << "\n";
    os << "min_dt = " << toml_real(c.min_dt) << "\n"
       << "viscous_number = " << toml_real(c.viscous_number) << "\n";
    os << "\n[ppe]\n"
       << "relaxation = " << toml_real(c.relaxation) << "\n"
       << "free_surface_threshold = " << toml_real(c.free_surface_threshold) << "\n"
       << "tolerance = " << toml_real(c.tolerance) << "\n"
       << "max_iterations = " << c.max_iterations << "\n"
       << "solver = " << toml_string(c.solver) << "\n"
       << "preconditioner = " << toml_string(c.preconditioner) << "\n"
       << "pressure_gradient = " << toml_string(c.pressure_gradient) << "\n"
       << "clamp_negative_pressure = " << (c.clamp_negative_pressure ? "true" : "false") << "\n";
    // The free-surface consistency keys only where they differ from their defaults, so that the
    // hash of every case written before they existed (old checkpoints, summaries) still matches.
    const CaseConfig defaults{};
    const auto flag = [&](const char* key, bool value, bool default_value)
    {
        if (value != default_value)
            os << key << " = " << (value ? "true" : "false") << "\n";
    };
    flag("wall_free_surface", c.wall_free_surface, defaults.wall_free_surface);
    flag("gradient_reference_density", c.gradient_reference_density,
         defaults.gradient_reference_density);
    flag("consistent_laplacian", c.consistent_laplacian, defaults.consistent_laplacian);
    flag("relaxation_full_support", c.relaxation_full_support, defaults.relaxation_full_support);
    os << "free_surface_divergence = " << toml_real(c.free_surface_divergence) << "\n"
       << "free_surface_condition = " << toml_string(c.free_surface_condition) << "\n"
       << "free_surface_offset = " << toml_real(c.free_surface_offset) << "\n";
    if (c.amg_reuse_steps != defaults.amg_reuse_steps)
        os << "amg_reuse_steps = " << c.amg_reuse_steps << "\n";
    if (c.amg_reuse_slack != defaults.amg_reuse_slack)
        os << "amg_reuse_slack = " << c.amg_reuse_slack << "\n";
    // Written unless "double", the precision of every build before the key existed: their cases
    // (and checkpoints) hash as "double" and can be resumed by saying so.
    if (c.matrix_precision != "double")
        os << "matrix_precision = " << toml_string(c.matrix_precision) << "\n";
    os << "\n[collision]\n"
       << "distance = " << toml_real(c.collision_distance) << "\n";
    // [shifting] only when it differs from its defaults (off), so that the hash of every case
    // written before the table existed, and with it old checkpoints and summaries, still match.
    if (c.shifting || c.shifting_coefficient != 2.0 || c.shifting_max != 0.1)
        os << "\n[shifting]\n"
           << "enabled = " << (c.shifting ? "true" : "false") << "\n"
           << "coefficient = " << toml_real(c.shifting_coefficient) << "\n"
           << "max_shift = " << toml_real(c.shifting_max) << "\n";
    os << "\n[boundary]\n"
       << "slip_ratio = " << toml_real(c.slip_ratio) << "\n"
       << "wall_layers = " << c.wall_layers << "\n"
       << "wall_guard = " << toml_real(c.wall_guard) << "\n";
    for (const auto& f : c.fluid_regions)
    {
        os << "\n[[fluid_region]]\n";
        write_shape(os, f.box, f.polygon, d);
        if (f.velocity != std::array<Real, 3>{0, 0, 0})
            os << "velocity = " << point_str(f.velocity, d) << "\n";
    }
    for (const auto& w : c.walls)
    {
        const bool inside = w.side == WallSpec::Side::inside;
        os << "\n[[wall]]\n"
           << "name = " << toml_string(w.name) << "\n";
        write_shape(os, w.box, w.polygon, d);
        os << "side = " << (inside ? "\"inside\"" : "\"outside\"") << "\n";
        if (inside)
            os << "open_top = " << (w.open_top ? "true" : "false") << "\n";
        if (w.slip_ratio >= 0)
            os << "slip_ratio = " << toml_real(w.slip_ratio) << "\n";
        else
            os << "# slip_ratio = " << toml_real(c.slip_ratio) << " (boundary.slip_ratio)\n";
        os << "measure_force = " << (w.measure_force ? "true" : "false") << "\n";
        if (w.moment_point)
            os << "moment_point = " << point_str(*w.moment_point, d) << "\n";
        else
            os << "# moment_point: centroid of the shape's x-z section\n";
        if (w.remove_at >= 0)
            os << "remove_at = " << toml_real(w.remove_at) << "\n";
        else
            os << "# remove_at: never\n";
    }
    for (const auto& g : c.gauges)
    {
        os << "\n[[gauge]]\n"
           << "name = " << toml_string(g.name) << "\n"
           << "x = " << toml_real(g.x) << "\n";
        if (d == 3)
            os << "y = " << toml_real(g.y) << "\n";
        // Only when not the default, so that the hash of every case written before the key
        // existed, and with it old checkpoints and summaries, still match.
        if (g.arrival_depth != GaugeSpec{}.arrival_depth)
            os << "arrival_depth = " << toml_real(g.arrival_depth) << "\n";
    }
    for (const auto& p : c.probes)
        os << "\n[[probe]]\n"
           << "name = " << toml_string(p.name) << "\n"
           << "position = " << point_str(p.position, d) << "\n"
           << (p.wall.empty() ? "" : "wall = " + toml_string(p.wall) + "\n");
    os << "\n[measure]\n"
       << "filter_cutoff_hz = " << toml_real(c.filter_cutoff_hz) << "\n"
       << "filter_order = " << c.filter_order << "\n"
       << "force_method = " << toml_string(c.force_method) << "\n";
    if (c.front_min_depth > 0)
        os << "front_min_depth = " << toml_real(c.front_min_depth) << "\n";
    else
        os << "# front_min_depth = " << toml_real(2 * c.spacing) << " (2 * particles.spacing)\n";
    if (c.front_origin_x)
        os << "front_origin_x = " << toml_real(*c.front_origin_x) << "\n";
    else
        os << "# front_origin_x: max x of the initial fluid\n";
    os << "\n[output]\n"
       << "vtk_interval = " << toml_real(c.vtk_interval) << "\n"
       << "series_interval = " << toml_real(c.series_interval) << "\n"
       << "write_markers = " << (c.write_markers ? "true" : "false") << "\n"
       << "checkpoint_interval = " << toml_real(c.checkpoint_interval) << "\n"
       << "checkpoint_wall_interval = " << toml_real(c.checkpoint_wall_interval) << "\n"
       << "checkpoint_keep = " << c.checkpoint_keep << "\n";
    os << "\n[checks]\n";
    if (c.max_speed > 0)
        os << "max_speed = " << toml_real(c.max_speed) << "\n";
    else
        os << "# max_speed: automatic, 20 sqrt(g H) with H the initial fluid height\n";
    os << "max_density_ratio = " << toml_real(c.max_density_ratio) << "\n";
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
