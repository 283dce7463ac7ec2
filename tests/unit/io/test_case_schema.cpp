// Tests of the case schema: its defaults against CaseConfig's member initialisers and the values
// a case gets, its ranges against --set overrides, and docs/case-format.md's key tables against
// the schema.
#include "isph/core/error.hpp"
#include "isph/io/case_file.hpp"
#include "isph/io/case_schema.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace
{

namespace schema = isph::io::schema;
using isph::io::CaseConfig;

const std::string minimal_2d = R"([case]
name = "min"
dimensions = 2
end_time = 1
[particles]
spacing = 0.05
[time]
cfl = 0.3
[[fluid_region]]
box = { min = [0, 0], max = [1, 1] }
[[wall]]
name = "tank"
box = { min = [0, 0], max = [2, 2] }
side = "inside"
[[gauge]]
name = "G1"
x = 0.5
[[probe]]
name = "P1"
position = [0.5, 0.5]
)";

const std::string minimal_3d = R"([case]
name = "min"
dimensions = 3
end_time = 1
[particles]
spacing = 0.05
[time]
cfl = 0.3
[[fluid_region]]
box = { min = [0, 0, 0], max = [1, 1, 1] }
[[wall]]
name = "tank"
box = { min = [0, 0, 0], max = [2, 1, 2] }
side = "inside"
[[gauge]]
name = "G1"
x = 0.5
y = 0.5
[[probe]]
name = "P1"
position = [0.5, 0.5, 0.5]
)";

/// The member of `k` in the matching struct of `c` (its first element for the array tables).
schema::Value value_in(const schema::Key& k, const CaseConfig& c)
{
    switch (k.bind.owner)
    {
    case schema::Owner::config:
        return k.bind.get(&c);
    case schema::Owner::fluid_region:
        return k.bind.get(&c.fluid_regions.at(0));
    case schema::Owner::wall:
        return k.bind.get(&c.walls.at(0));
    case schema::Owner::gauge:
        return k.bind.get(&c.gauges.at(0));
    case schema::Owner::probe:
        return k.bind.get(&c.probes.at(0));
    case schema::Owner::support:
        return c.walls.at(0).supports.empty() ? schema::Value{}
                                              : k.bind.get(&c.walls.at(0).supports.at(0));
    case schema::Owner::none:
        break;
    }
    return {};
}

std::string name_of(const schema::Key& k)
{
    return std::string(k.table) + "." + std::string(k.key);
}

TEST(CaseSchema, MemberInitialisersAreTheSchemaDefaults)
{
    // CaseConfig{} is the 2D case: the members start at the schema's 2D defaults.
    const CaseConfig config;
    const isph::io::FluidRegionSpec region;
    const isph::io::WallSpec wall;
    const isph::io::GaugeSpec gauge;
    const isph::io::ProbeSpec probe;
    const isph::io::SupportSpec support;
    int checked = 0;
    for (const auto& k : schema::keys())
    {
        if (k.def.kind != schema::Default::Kind::value || k.bind.owner == schema::Owner::none)
            continue;
        const void* object = nullptr;
        switch (k.bind.owner)
        {
        case schema::Owner::config:
            object = &config;
            break;
        case schema::Owner::fluid_region:
            object = &region;
            break;
        case schema::Owner::wall:
            object = &wall;
            break;
        case schema::Owner::gauge:
            object = &gauge;
            break;
        case schema::Owner::probe:
            object = &probe;
            break;
        case schema::Owner::support:
            object = &support;
            break;
        case schema::Owner::none:
            break;
        }
        EXPECT_EQ(k.bind.get(object), k.def.in_2d)
            << name_of(k) << ": the member initialiser in case_config.hpp is not the default";
        ++checked;
    }
    EXPECT_GT(checked, 50);
    EXPECT_EQ(schema::key("particles", "smoothing_ratio").def.in(3),
              schema::Value(isph::io::default_smoothing_ratio(3)));
}

TEST(CaseSchema, DefaultsLieInTheirRanges)
{
    // A default outside its range is a sentinel ("stored as -1"), which the docs must explain.
    for (const auto& k : schema::keys())
    {
        if (k.def.kind != schema::Default::Kind::value || !k.doc_default.empty())
            continue;
        for (const int d : {2, 3})
        {
            const schema::Value& v = k.def.in(d);
            if (const auto* r = std::get_if<isph::Real>(&v))
            {
                EXPECT_TRUE(k.range.contains(*r)) << name_of(k);
            }
            if (const auto* i = std::get_if<long long>(&v))
            {
                EXPECT_TRUE(*i >= k.min && *i <= k.max) << name_of(k);
            }
            if (const auto* s = std::get_if<std::string>(&v); s && k.type == schema::Type::choice)
            {
                EXPECT_NE(std::find(k.choices.begin(), k.choices.end(), *s), k.choices.end())
                    << name_of(k);
            }
        }
    }
}

TEST(CaseSchema, KeysAreUniqueDocumentedAndEveryTableHasKeys)
{
    std::set<std::string> seen;
    for (const auto& k : schema::keys())
    {
        EXPECT_TRUE(seen.insert(name_of(k)).second) << name_of(k) << " twice";
        EXPECT_FALSE(k.doc.empty()) << name_of(k) << " has no doc line";
    }
    for (const auto& t : schema::tables())
        EXPECT_FALSE(schema::keys_of(t.name).empty()) << t.name;
    EXPECT_THROW((void)schema::key("ppe", "no_such_key"), std::logic_error);
}

TEST(CaseSchema, ACaseWithoutTheKeysGetsTheSchemaDefaults)
{
    for (const auto& [text, d] : {std::pair{minimal_2d, 2}, std::pair{minimal_3d, 3}})
    {
        const CaseConfig c = isph::io::parse_case_string(text, "min.toml");
        for (const auto& k : schema::keys())
            if (k.def.kind == schema::Default::Kind::value && k.bind.owner != schema::Owner::none &&
                k.bind.owner != schema::Owner::support) // a minimal case has no supports
            {
                EXPECT_EQ(value_in(k, c), k.def.in(d)) << name_of(k) << " in " << d << "D";
            }
    }
}

/// The message of the InputError that `overrides` raise on the minimal 2D case ("" if none).
std::string error_of(const std::string& override_spec)
{
    try
    {
        (void)isph::io::parse_case_string(minimal_2d, "min.toml", {override_spec});
    }
    catch (const isph::InputError& e)
    {
        return e.what();
    }
    return "";
}

TEST(CaseSchema, OverridesAreCheckedAgainstTheEntries)
{
    int checked = 0;
    for (const auto& t : schema::tables())
    {
        if (t.kind == schema::TableSpec::Kind::sub)
            continue;
        const bool array = t.kind == schema::TableSpec::Kind::array;
        for (const schema::Key* k : schema::keys_of(t.name))
        {
            // The element addressed as table[0].key, a plain table as table.key.
            const std::string full =
                std::string(t.name) + (array ? "[0]." : ".") + std::string(k->key);
            std::string value, expected;
            switch (k->type)
            {
            case schema::Type::real:
                if (k->range.is_any() || k->key == "arrival_depth" || k->key == "end_time")
                    continue; // any number, or a range set by code
                value = schema::toml_real(k->range.lo - 1);
                expected = "is out of range: " + k->range.text();
                break;
            case schema::Type::integer:
                if (!k->choices.empty())
                    continue;
                value = std::to_string(k->max + 1);
                expected = "is out of range: must be an integer in [" + std::to_string(k->min) +
                           ", " + std::to_string(k->max) + "]";
                break;
            case schema::Type::boolean:
                value = "1";
                expected = "wrong type: expected a boolean";
                break;
            case schema::Type::choice:
                value = "\"zzzz\"";
                expected = "is not valid: must be one of";
                break;
            default:
                continue;
            }
            const std::string msg = error_of(full + "=" + value);
            EXPECT_NE(msg.find("key '" + full + "'"), std::string::npos) << full << ": " << msg;
            EXPECT_NE(msg.find(expected), std::string::npos) << full << ": " << msg;
            EXPECT_NE(msg.find("(from --set '" + full + "=" + value + "')"), std::string::npos)
                << msg;
            ++checked;
        }
    }
    EXPECT_GT(checked, 50);
    // An unknown key is refused with the schema's keys.
    EXPECT_NE(error_of("checks.zzzzzzzzzz=1").find("valid keys: max_speed, max_density_ratio"),
              std::string::npos);
}

TEST(CaseSchema, ResolvedCaseNamesEveryKeyOfAFullCase)
{
    // Every optional key set: each key of the schema appears in the resolved case (as a value or
    // as a comment), in the schema's tables.
    std::vector<std::string> overrides{"particles.position_jitter=0.01",
                                       "ppe.wall_free_surface=false",
                                       "ppe.gradient_reference_density=false",
                                       "ppe.consistent_laplacian=false",
                                       "ppe.relaxation_full_support=true",
                                       "ppe.amg_reuse_steps=3",
                                       "ppe.amg_reuse_slack=1",
                                       "ppe.amg_spectral_radius_steps=0",
                                       "shifting.enabled=true",
                                       "fluid_region[0].velocity=[1, 0, 0]",
                                       "fluid_region[0].around_obstacles=true",
                                       "wall[0].slip_ratio=0.5",
                                       "wall[0].moment_point=[0, 0, 0]",
                                       "wall[0].remove_at=1",
                                       "wall[0].motion=prescribed",
                                       "wall[0].motion_law=sinusoid",
                                       "wall[0].motion_amplitude=[0.01, 0, 0]",
                                       "wall[0].motion_period=1",
                                       "wall[0].motion_phase=0.5",
                                       "wall[0].motion_start=0.1",
                                       "wall[0].motion_end=0.9",
                                       "gauge[0].arrival_depth=0.01",
                                       "probe[0].wall=tank",
                                       "measure.front_min_depth=0.1",
                                       "measure.front_origin_x=0",
                                       "checks.max_speed=3",
                                       "ppe.petsc_ksp=gmres",
                                       "ppe.petsc_pc=gamg",
                                       "ppe.petsc_options=-ksp_view"};
    const CaseConfig c = isph::io::parse_case_string(minimal_3d, "min.toml", overrides);
    const std::string resolved = isph::io::resolved_case_toml(c);
    for (const auto& k : schema::keys())
    {
        if (k.table == "box" || k.table == "extrude" || k.key == "polygon" || k.key == "extrude" ||
            k.key.starts_with("mesh") || k.key == "dt" || k.key == "motion_velocity" ||
            k.key == "motion_table" || k.key == "motion_table_file" || k.table == "support" ||
            k.key == "backend" ||
            (k.table == "wall" &&
             (k.key == "density" || k.key == "mass" || k.key == "added_mass" ||
              k.key == "friction" || k.key == "substeps" || k.key == "support")))
            continue; // the minimal case has boxes (no mesh), an adaptive step and a sinusoidal
                      // wall (the other laws' keys: PrescribedMotionKeysReadBack; a free wall's:
                      // FreeBodyKeysReadBack; ppe.backend's other value, "petsc", is refused by
                      // a binary without the PETSc backend)
        EXPECT_NE(resolved.find("\n" + std::string(k.key) + " = "), std::string::npos)
            << name_of(k) << " missing in\n"
            << resolved;
    }
    EXPECT_EQ(isph::io::parse_case_string(resolved, "resolved.toml").dimensions, 3);
}

std::vector<std::string> lines_of(const std::string& text)
{
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        out.push_back(line);
    return out;
}

TEST(CaseSchema, DocumentedTablesMatchTheSchema)
{
    const std::string path = std::string(ISPH_SOURCE_DIR) + "/docs/case-format.md";
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << path;
    std::ostringstream text;
    text << in.rdbuf();
    const std::string doc = text.str();
    for (const auto& t : schema::tables())
        if (t.kind != schema::TableSpec::Kind::sub)
        {
            EXPECT_NE(doc.find("<!-- schema-table: " + std::string(t.name) + " -->"),
                      std::string::npos)
                << "docs/case-format.md has no generated table of [" << t.name << "]";
        }
    const std::string generated = schema::with_generated_tables(doc);
    if (generated == doc)
        return;
    const auto a = lines_of(doc);
    const auto b = lines_of(generated);
    std::string diff;
    for (std::size_t i = 0; i < std::max(a.size(), b.size()) && diff.size() < 4000; ++i)
    {
        const std::string la = i < a.size() ? a[i] : "";
        const std::string lb = i < b.size() ? b[i] : "";
        if (la != lb)
            diff += "line " + std::to_string(i + 1) + ":\n- " + la + "\n+ " + lb + "\n";
    }
    ADD_FAILURE() << "docs/case-format.md's key tables differ from the case schema; rewrite them "
                     "with\n  build/isph_case_format_doc docs/case-format.md\n"
                  << diff;
}

} // namespace

TEST(CaseSchema, PrescribedMotionKeysReadBack)
{
    // Each law's keys go into the resolved case, and the resolved case reads back to the same
    // motion; a fixed wall's resolved case has no motion key (older cases hash the same).
    const CaseConfig fixed = isph::io::parse_case_string(minimal_3d, "min.toml");
    EXPECT_EQ(isph::io::resolved_case_toml(fixed).find("motion"), std::string::npos);
    const CaseConfig moving = isph::io::parse_case_string(
        minimal_3d, "min.toml",
        {"wall[0].motion=prescribed", "wall[0].motion_law=constant_velocity",
         "wall[0].motion_velocity=[0, 0, 1.5]", "wall[0].motion_end=0.2"});
    const CaseConfig again =
        isph::io::parse_case_string(isph::io::resolved_case_toml(moving), "resolved.toml");
    ASSERT_TRUE(again.walls[0].motion_velocity);
    EXPECT_EQ((*again.walls[0].motion_velocity)[2], 1.5);
    EXPECT_EQ(*again.walls[0].motion_end, 0.2);
    const CaseConfig table =
        isph::io::parse_case_string(minimal_3d, "min.toml",
                                    {"wall[0].motion=prescribed", "wall[0].motion_law=table",
                                     "wall[0].motion_table=[[0, 0, 0, 0], [0.5, 0, 0, 0.25]]"});
    const std::string resolved = isph::io::resolved_case_toml(table);
    EXPECT_NE(resolved.find("motion_table = [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.25]]"),
              std::string::npos)
        << resolved;
    EXPECT_EQ(isph::io::parse_case_string(resolved, "resolved.toml").walls[0].motion_table,
              table.walls[0].motion_table);
}

TEST(CaseSchema, PrescribedMotionKeysAreChecked)
{
    // Each refusal names the key and says what is valid.
    const auto error_of = [](const std::vector<std::string>& overrides)
    {
        try
        {
            (void)isph::io::parse_case_string(minimal_3d, "min.toml", overrides);
        }
        catch (const isph::InputError& e)
        {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(
        error_of({"wall[0].motion_law=table"}).find("only valid with motion = \"prescribed\""),
        std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed"}).find("motion_law"), std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed", "wall[0].motion_law=constant_velocity"})
                  .find("needs the velocity"),
              std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed", "wall[0].motion_law=sinusoid",
                        "wall[0].motion_amplitude=[0.1, 0, 0]"})
                  .find("motion_period"),
              std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed", "wall[0].motion_law=constant_velocity",
                        "wall[0].motion_velocity=[0, 0, 1]", "wall[0].motion_period=1"})
                  .find("belongs to motion_law = \"sinusoid\""),
              std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed", "wall[0].motion_law=table",
                        "wall[0].motion_table=[[0, 0, 0, 0], [0, 0, 0, 1]]"})
                  .find("must increase strictly"),
              std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed", "wall[0].motion_law=table",
                        "wall[0].motion_table=[[0, 0, 0], [1, 0, 0]]"})
                  .find("expected a row of 4 numbers"),
              std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=prescribed", "wall[0].motion_law=constant_velocity",
                        "wall[0].motion_velocity=[0, 0, 1]", "wall[0].motion_start=0.5",
                        "wall[0].motion_end=0.2"})
                  .find("must be > motion_start"),
              std::string::npos);
    EXPECT_NE(error_of({"wall[0].motion=flying"})
                  .find("must be one of \"fixed\" | \"prescribed\" | \"free\""),
              std::string::npos);
}

namespace
{
// A 2D tank with a free box on two supports (issue 25's keys).
const std::string free_box_2d = R"(
[case]
name = "free"
dimensions = 2
end_time = 0.1
[particles]
spacing = 0.01
[time]
cfl = 0.2
[[fluid_region]]
box = { min = [0.0, 0.0], max = [0.2, 0.1] }
[[wall]]
name = "tank"
box = { min = [0.0, 0.0], max = [1.0, 0.5] }
side = "inside"
[[wall]]
name = "girder"
box = { min = [0.5, 0.1], max = [0.7, 0.16] }
side = "outside"
motion = "free"
density = 1200.0
friction = 0.4
[[wall.support]]
name = "left"
min = [0.5, 0.09]
max = [0.52, 0.1]
friction = 0.6
[[wall.support]]
name = "right"
min = [0.68, 0.09]
max = [0.7, 0.1]
capacity = 150.0
)";

std::string free_error_of(const std::string& text, const std::vector<std::string>& overrides)
{
    try
    {
        (void)isph::io::parse_case_string(text, "free.toml", overrides);
    }
    catch (const isph::InputError& e)
    {
        return e.what();
    }
    return "no error";
}
} // namespace

TEST(CaseSchema, FreeBodyKeysReadBack)
{
    const CaseConfig c = isph::io::parse_case_string(free_box_2d, "free.toml");
    const auto& w = c.walls.at(1);
    EXPECT_EQ(w.motion, "free");
    ASSERT_TRUE(w.density);
    EXPECT_EQ(*w.density, 1200.0);
    EXPECT_EQ(w.friction, 0.4);
    ASSERT_EQ(w.supports.size(), 2u);
    EXPECT_EQ(w.supports[0].name, "left");
    EXPECT_EQ(w.supports[0].friction, 0.6);
    EXPECT_EQ(w.supports[1].friction, 0.5); // the schema's default
    EXPECT_EQ(w.supports[1].capacity, 150.0);
    EXPECT_EQ(w.supports[1].max[0], 0.7);
    // The resolved case reads back to the same supports.
    const std::string resolved = isph::io::resolved_case_toml(c);
    const CaseConfig again = isph::io::parse_case_string(resolved, "resolved.toml");
    ASSERT_EQ(again.walls.at(1).supports.size(), 2u) << resolved;
    EXPECT_EQ(again.walls.at(1).supports[1].capacity, 150.0);
    EXPECT_EQ(again.walls.at(1).supports[0].min[1], 0.09);
    // --set addresses a support by name or index.
    const CaseConfig set = isph::io::parse_case_string(
        free_box_2d, "free.toml",
        {"wall.girder.support.right.friction=0.2", "wall[1].support[0].capacity=80"});
    EXPECT_EQ(set.walls.at(1).supports[1].friction, 0.2);
    EXPECT_EQ(set.walls.at(1).supports[0].capacity, 80.0);
    EXPECT_NE(free_error_of(free_box_2d, {"wall.girder.support.middle.friction=0.2"})
                  .find("no support named 'middle'"),
              std::string::npos);
}

TEST(CaseSchema, FreeBodyKeysAreChecked)
{
    // Each refusal names the key and what is valid.
    EXPECT_NE(free_error_of(free_box_2d, {"wall[1].mass=3"}).find("one of 'density' and 'mass'"),
              std::string::npos);
    EXPECT_NE(free_error_of(free_box_2d, {"wall[0].motion=free"}).find("needs an obstacle"),
              std::string::npos);
    EXPECT_NE(free_error_of(free_box_2d, {"wall[0].friction=0.3"})
                  .find("only valid with motion = \"free\""),
              std::string::npos);
    std::string no_density = free_box_2d;
    no_density.replace(no_density.find("density = 1200.0"), 16, "");
    EXPECT_NE(free_error_of(no_density, {}).find("needs the wall's density"), std::string::npos);
    std::string bad_box = free_box_2d;
    bad_box.replace(bad_box.find("max = [0.52, 0.1]"), 17, "max = [0.49, 0.1]");
    const std::string e = free_error_of(bad_box, {});
    EXPECT_NE(e.find("wall[1].support[0].max"), std::string::npos) << e;
    std::string unknown = free_box_2d;
    unknown.replace(unknown.find("capacity = 150.0"), 16, "capacty = 150.0");
    EXPECT_NE(free_error_of(unknown, {}).find("capacty"), std::string::npos);
    std::string dup = free_box_2d;
    dup.replace(dup.find("name = \"right\""), 14, "name = \"left\"");
    EXPECT_NE(free_error_of(dup, {}).find("duplicate support name"), std::string::npos);
}

TEST(CaseSchema, MotionTableFromACsvFile)
{
    // motion_law = "table" with its rows in a CSV file beside the case: a header line and
    // comments skipped, the rows read as motion_table would give them; the resolved case
    // holds the rows (so a restart checks them) and names the file in a comment.
    const auto dir = std::filesystem::temp_directory_path() / "isph_motion_table_test";
    std::filesystem::create_directories(dir);
    {
        std::ofstream csv(dir / "gate.csv");
        csv << "# gate lift\nt_s,dx_m,dy_m,dz_m\n0, 0, 0, 0\n0.5, 0, 0, 0.25 # half way\n"
               "1.0, 0, 0, 0.4\n";
    }
    const std::string case_path = (dir / "case.toml").string();
    {
        std::ofstream out(case_path);
        out << minimal_3d;
    }
    const CaseConfig c = isph::io::read_case_file(
        case_path, {"wall[0].motion=prescribed", "wall[0].motion_law=table",
                    "wall[0].motion_table_file=\"gate.csv\""});
    ASSERT_EQ(c.walls[0].motion_table.size(), 3u);
    EXPECT_EQ(c.walls[0].motion_table[1][0], 0.5);
    EXPECT_EQ(c.walls[0].motion_table[1][3], 0.25);
    const std::string resolved = isph::io::resolved_case_toml(c);
    EXPECT_NE(resolved.find("# motion_table_file: \"gate.csv\""), std::string::npos) << resolved;
    EXPECT_EQ(isph::io::parse_case_string(resolved, "resolved.toml").walls[0].motion_table,
              c.walls[0].motion_table);
    // A bad row names the CSV file and its line.
    {
        std::ofstream csv(dir / "bad.csv");
        csv << "0, 0, 0, 0\n0.5, 0, 0\n";
    }
    try
    {
        (void)isph::io::read_case_file(case_path,
                                       {"wall[0].motion=prescribed", "wall[0].motion_law=table",
                                        "wall[0].motion_table_file=\"bad.csv\""});
        ADD_FAILURE() << "a short row was accepted";
    }
    catch (const isph::InputError& e)
    {
        const std::string what = e.what();
        EXPECT_NE(what.find("bad.csv"), std::string::npos) << what;
        EXPECT_NE(what.find(":2"), std::string::npos) << what;
        EXPECT_NE(what.find("expected a row of 4 numbers"), std::string::npos) << what;
    }
    std::filesystem::remove_all(dir);
}
