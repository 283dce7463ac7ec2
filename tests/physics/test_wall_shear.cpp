// Wall shear of the virtual-marker wall (founding paper, eqs. 1-3): a slab on a flat bed, driven
// along the bed by a body force switched on at t = 0 (Stokes' first problem for a suddenly
// applied body force). No-slip (beta = 0) must give the analytic viscous layer, free slip
// (beta = 1) no wall shear at all, and the blend beta = 0.5 a partial slip in between.
//
// Exact solution. u_t = g + nu u_zz for z > 0, u(z, 0) = 0.
// - No-slip bed, u(0, t) = 0. With u = g t - w: w_t = nu w_zz, w(z, 0) = 0, w(0, t) = g t.
//   Carslaw & Jaeger, Conduction of Heat in Solids, 2nd ed. (1959), sec. 2.5: a surface
//   temperature k t^(n/2) gives v = k Gamma(n/2 + 1) (4 t)^(n/2) i^n erfc(eta),
//   eta = z / (2 sqrt(nu t)). With n = 2: w = 4 g t i^2erfc(eta), so
//       u(z, t) = g t [1 - 4 i^2erfc(eta)],
//   i^2erfc(x) = [(1 + 2 x^2) erfc(x) - (2 / sqrt(pi)) x exp(-x^2)] / 4 (C&J appendix II,
//   from the recurrence 2n i^n erfc = i^(n-2) erfc - 2x i^(n-1) erfc), i^2erfc(0) = 1/4, so
//   u(0) = 0 as it must. Wall shear (d/dx i^n erfc = -i^(n-1) erfc, ierfc(0) = 1/sqrt(pi)):
//       tau_w = rho nu u_z(0) = 2 rho g sqrt(nu t / pi).
//   WallShear.AnalyticProfileAgainstFiniteDifferences checks the formula against a direct
//   finite-difference solution of the same problem.
// - Free slip, u_z(0) = 0: u = g t at every height (no deficit, no wall shear).
// - Blend: v_w = beta M v_v + (1 - beta) R v_v has the tangential part (2 beta - 1) v_v. For a
//   profile linear across the wall layers, a wall particle at depth d below the surface (its
//   marker at height d) then gives u(0) = b u_z(0) (Navier slip) with b = beta d / (1 - beta):
//   b = d at beta = 0.5. The wall layers sit at d = dp/2 ... (wall_layers - 1/2) dp, so the
//   beta = 0.5 profile must lie between the Navier-slip solutions for b = dp/2 and b = 5 dp/2
//   (3 layers). Those are computed here by finite differences (no closed form needed).
//
// Set-up. The case format has no initial velocity, so the slab is set in motion by a body force
// along x ("gravity" = [g, 0]); in the frame of the bed this is the same Stokes-layer problem.
// With zero vertical gravity and free surfaces all round, the pressure of the exact solution is
// zero, so the run tests the viscous wall condition and little else. The slab has no end walls:
// it slides along a long bed (a thick obstacle box, so that the wall layers of its lower face are
// far from the fluid) and is measured in its middle, away from its free ends, where the flow is
// u(z) only (the end faces disturb a region of the size of the layer thickness sqrt(nu t)).
// Velocity profiles come from the last .vtu frame, read by a small reader for exactly the
// format of src/isph/io/vtk_writer.cpp.
//
// Numbers. dp = 5 mm, h = 1.3 dp, nu = 1e-2 m^2/s, g = 1 m/s^2, t = 0.2 s: delta = sqrt(nu t) =
// 44.7 mm = 6.9 h, so the layer (deficit > 1 % up to z = 3.3 delta) spans ~30 particle rows;
// the slab (0.6 m x 0.2 m) is 4.5 delta deep, where the deficit is 2e-4 g t, and the measuring
// window |x - x_mean| < 0.1 m is 4.5 delta from either end. The slab moves g t^2 / 2 = 4 dp.
// dt = 5e-4 s: viscous number nu dt / h^2 = 0.118, and the first-order time error of the
// viscous term is O(dt / t) = 0.25 %.
#include "run_helpers.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

using namespace isph;

namespace
{

constexpr double nu = 1.0e-2;
constexpr double g = 1.0;
constexpr double rho = 1000.0;
constexpr double end_time = 0.2;
constexpr double slab_length = 0.6, slab_height = 0.2;
constexpr double window_half = 0.1; // measuring window around the slab's mean x
constexpr double dp_fine = 0.005, dp_coarse = 0.01;
constexpr int wall_layers = 3;

std::string wall_shear_case(const std::string& name, double dp, double beta)
{
    char text[2048];
    std::snprintf(text, sizeof text, R"(
[case]
name = "%s"
dimensions = 2
end_time = %.17g
[fluid]
density = %.17g
kinematic_viscosity = %.17g
gravity = [%.17g, 0.0]
[particles]
spacing = %.17g
[time]
dt = 5.0e-4
[ppe]
relaxation = 0.01
[boundary]
slip_ratio = %.17g
wall_layers = %d
[[fluid_region]]
box = { min = [0.0, 0.0], max = [%.17g, %.17g] }
[[wall]]
name = "bed"
box = { min = [-0.2, -0.1], max = [0.9, 0.0] }
side = "outside"
measure_force = true
[output]
vtk_interval = %.17g
series_interval = 0.005
)",
                  name.c_str(), end_time, rho, nu, g, dp, beta, wall_layers, slab_length,
                  slab_height, end_time);
    return text;
}

/// i^2 erfc(x) (Carslaw & Jaeger, appendix II).
double i2erfc(double x)
{
    return 0.25 * ((1 + 2 * x * x) * std::erfc(x) - 2 / std::sqrt(M_PI) * x * std::exp(-x * x));
}

/// No-slip Stokes layer under a body force g switched on at t = 0.
double stokes_layer_u(double z, double t)
{
    return g * t * (1 - 4 * i2erfc(z / (2 * std::sqrt(nu * t))));
}

/// Finite-difference solution of u_t = g + nu u_zz, u(z, 0) = 0, with the Navier condition
/// u(0) = b u_z(0) (b = 0: no-slip; second-order one-sided wall derivative), explicit central
/// differences on z in [0, 0.5] m (zero gradient at the top, 11 sqrt(nu t) away). Returns the
/// profile at the end time, sampled by linear interpolation.
struct FdProfile
{
    double dz = 5e-4, time = 0;
    std::vector<double> u;
    double at(double z) const
    {
        const double s = z / dz;
        const auto k = static_cast<std::size_t>(s);
        return u[k] + (s - k) * (u[k + 1] - u[k]);
    }
};

FdProfile solve_navier_slip_fd(double b, double t_end)
{
    FdProfile p;
    const double dz = p.dz, dt = 0.25 * dz * dz / nu;
    std::vector<double> u(1001, 0.0), next(u.size());
    const int steps = static_cast<int>(std::lround(t_end / dt));
    for (int s = 0; s < steps; ++s)
    {
        for (std::size_t k = 1; k + 1 < u.size(); ++k)
            next[k] = u[k] + dt * (g + nu * (u[k + 1] - 2 * u[k] + u[k - 1]) / (dz * dz));
        // u0 = b (-3 u0 + 4 u1 - u2) / (2 dz)
        next[0] = b * (4 * next[1] - next[2]) / (2 * dz + 3 * b);
        next.back() = next[next.size() - 2];
        u.swap(next);
    }
    p.time = steps * dt;
    p.u = u;
    return p;
}

// ---- A reader for exactly the .vtu isph writes (src/isph/io/vtk_writer.cpp): XML header,
// every DataArray format="appended", AppendedData encoding="raw" introduced by '_', each
// block a UInt64 byte count followed by the bytes, in the machine's byte order.
struct Vtu
{
    std::size_t points = 0;
    std::map<std::string, std::vector<double>> float64; // "Points" for the coordinates
    std::map<std::string, std::vector<std::uint8_t>> uint8;
};

std::string attribute(const std::string& element, const std::string& key)
{
    const std::string pattern = " " + key + "=\"";
    const auto a = element.find(pattern);
    if (a == std::string::npos)
        return {};
    const auto b = a + pattern.size();
    return element.substr(b, element.find('"', b) - b);
}

Vtu read_vtu(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw std::runtime_error("cannot open " + path);
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string file = buffer.str();
    const std::string marker = "<AppendedData encoding=\"raw\">\n_";
    const auto data_at = file.find(marker);
    if (data_at == std::string::npos ||
        attribute(file.substr(0, data_at), "header_type") != "UInt64")
        throw std::runtime_error(path + ": not a raw-appended .vtu with UInt64 headers");
    const std::size_t base = data_at + marker.size();
    const std::string xml = file.substr(0, data_at);
    Vtu v;
    v.points = std::stoul(attribute(xml, "NumberOfPoints"));
    const auto points_at = xml.find("<Points>");
    for (std::size_t at = xml.find("<DataArray"); at != std::string::npos;
         at = xml.find("<DataArray", at + 1))
    {
        const std::string element = xml.substr(at, xml.find("/>", at) - at);
        std::string name = attribute(element, "Name");
        if (name.empty() && at > points_at)
            name = "Points";
        const std::string type = attribute(element, "type");
        const std::size_t offset = base + std::stoul(attribute(element, "offset"));
        std::uint64_t bytes = 0;
        if (offset + sizeof bytes > file.size())
            throw std::runtime_error(path + ": array '" + name + "' starts past the end");
        std::memcpy(&bytes, file.data() + offset, sizeof bytes);
        if (offset + sizeof bytes + bytes > file.size())
            throw std::runtime_error(path + ": array '" + name + "' runs past the end");
        const char* data = file.data() + offset + sizeof bytes;
        if (type == "Float64")
        {
            auto& a = v.float64[name];
            a.resize(bytes / sizeof(double));
            std::memcpy(a.data(), data, bytes);
        }
        else if (type == "UInt8")
            v.uint8[name].assign(data, data + bytes);
    }
    return v;
}

/// Time and file of the last entry of a .pvd collection.
std::pair<double, std::string> last_pvd_entry(const std::string& path)
{
    std::ifstream in(path);
    std::string line, file;
    double time = -1;
    while (std::getline(in, line))
        if (line.find("<DataSet") != std::string::npos)
        {
            time = std::stod(attribute(line, "timestep"));
            file = attribute(line, "file");
        }
    return {time, file};
}

/// Mean x-velocity of the fluid particles in the middle of the slab, binned by height into rows
/// of thickness dp (the particles stay on their lattice rows: the exact flow has no vertical
/// velocity).
struct Profile
{
    double dp = 0, beta = 0, time = 0;
    std::vector<double> z, u;
    std::vector<int> count;
    double bed_fx_viscous = 0;   // N per metre of width, at the end time
    double first_wall_row_u = 0; // mean x-velocity of the wall row at depth dp/2 (window)
    nlohmann::json summary;
};

Profile run_profile(const std::string& name, double dp, double beta)
{
    const std::string out = physics_test::run_case_text(wall_shear_case(name, dp, beta), name);
    const auto [time, file] = last_pvd_entry(out + "/particles.pvd");
    const Vtu vtu = read_vtu(out + "/" + file);
    const auto& x = vtu.float64.at("Points");
    const auto& v = vtu.float64.at("velocity_m_s");
    const auto& kind = vtu.uint8.at("kind");
    const auto fluid = static_cast<std::uint8_t>(Kind::fluid);
    double x_mean = 0;
    int n_fluid = 0;
    for (std::size_t i = 0; i < vtu.points; ++i)
        if (kind[i] == fluid)
        {
            x_mean += x[3 * i];
            ++n_fluid;
        }
    x_mean /= n_fluid;
    const auto rows = static_cast<std::size_t>(std::lround(slab_height / dp));
    Profile p;
    p.dp = dp;
    p.beta = beta;
    p.time = time;
    p.z.assign(rows, 0.0);
    p.u.assign(rows, 0.0);
    p.count.assign(rows, 0);
    for (std::size_t i = 0; i < vtu.points; ++i)
    {
        if (kind[i] != fluid || std::abs(x[3 * i] - x_mean) > window_half)
            continue;
        const double z = x[3 * i + 2];
        if (z < 0 || z >= rows * dp)
            continue;
        const auto k = static_cast<std::size_t>(z / dp);
        p.z[k] += z;
        p.u[k] += v[3 * i];
        ++p.count[k];
    }
    int n_wall = 0;
    for (std::size_t i = 0; i < vtu.points; ++i)
        if (kind[i] != fluid && std::abs(x[3 * i] - x_mean) <= window_half &&
            std::abs(x[3 * i + 2] + 0.5 * dp) < 1e-3 * dp)
        {
            p.first_wall_row_u += v[3 * i];
            ++n_wall;
        }
    p.first_wall_row_u /= std::max(n_wall, 1);
    for (std::size_t k = 0; k < rows; ++k)
        if (p.count[k] > 0)
        {
            p.z[k] /= p.count[k];
            p.u[k] /= p.count[k];
        }
    const auto forces = physics_test::read_csv(out + "/forces.csv");
    p.bed_fx_viscous = forces.at("bed_fx_viscous_N_per_m").back();
    std::ifstream in(out + "/summary.json");
    p.summary = nlohmann::json::parse(in);
    return p;
}

/// No-slip wall shear force on the bed under the slab, per metre of width.
double analytic_bed_force(double t)
{
    return 2 * rho * g * std::sqrt(nu * t / M_PI) * slab_length;
}

/// Each run is made once, on first use, for all the tests below; its profile is printed.
const Profile& profile(double dp, double beta)
{
    static std::map<std::pair<double, double>, Profile> cache;
    auto it = cache.find({dp, beta});
    if (it != cache.end())
        return it->second;
    char name[64];
    std::snprintf(name, sizeof name, "wall_shear_dp%03d_beta%03d",
                  static_cast<int>(std::lround(dp * 1e4)),
                  static_cast<int>(std::lround(beta * 100)));
    const Profile& p =
        cache.emplace(std::make_pair(dp, beta), run_profile(name, dp, beta)).first->second;
    std::printf("wall shear, dp = %.4f m, beta = %.2f, t = %.4f s (g t = %.4f m/s), %s steps, "
                "%.1f s wall\n",
                dp, beta, p.time, g * p.time, p.summary["steps"].dump().c_str(),
                p.summary["wall_time_s"].get<double>());
    std::printf("  %8s %4s %10s %13s %10s\n", "z [m]", "n", "u_sim/gt", "u_noslip/gt", "diff/gt");
    for (std::size_t k = 0; k < p.z.size(); ++k)
    {
        const double gt = g * p.time, ue = stokes_layer_u(p.z[k], p.time);
        std::printf("  %8.5f %4d %10.5f %13.5f %10.5f\n", p.z[k], p.count[k], p.u[k] / gt, ue / gt,
                    (p.u[k] - ue) / gt);
    }
    std::printf("  bed viscous fx %.5g N/m; no-slip analytic tau_w L = %.5g N/m\n",
                p.bed_fx_viscous, analytic_bed_force(p.time));
    std::printf(
        "  first wall row (depth dp/2, set at t - dt): u = %.5f g t; no-slip image -u(first "
        "fluid row) = %.5f g t\n",
        p.first_wall_row_u / (g * p.time), -p.u.front() / (g * p.time));
    return p;
}

void expect_clean_run(const Profile& p)
{
    EXPECT_EQ(p.summary["walls"]["max_fluid_particles_inside"].get<long>(), 0);
    EXPECT_EQ(p.summary["particles"]["removed_out_of_domain"].get<long>(), 0);
    // Mass is conserved exactly: no particle is created or removed.
    EXPECT_EQ(p.summary["mass"]["relative_change"].get<double>(), 0.0);
    EXPECT_NEAR(p.time, end_time, 1e-9);
    for (std::size_t k = 0; k < p.z.size(); ++k)
        EXPECT_GE(p.count[k], 15) << "row " << k << " of the measuring window is nearly empty";
}

/// max_k |u_sim - u_noslip| / (g t) over the rows.
double no_slip_error(const Profile& p)
{
    double worst = 0;
    for (std::size_t k = 0; k < p.z.size(); ++k)
        worst = std::max(worst, std::abs(p.u[k] - stokes_layer_u(p.z[k], p.time)) / (g * p.time));
    return worst;
}

// Discretisation tolerance of the no-slip profile, from the two error sources of the wall:
// 1. (first order, dominant) The marker velocity is a Shepard average over fluid particles only.
//    For the first wall row (depth dp/2) the marker sits on the first fluid row, but the wall
//    cuts its kernel support, so the average is centred at dp/2 + eps above the bed instead of
//    dp/2 (eps = 0.28 dp for Wendland C2, h = 1.3 dp; first_marker_offset() below): that row
//    carries v_w = -u(dp/2 + eps), more negative than the mirror image -u(dp/2). Had every wall
//    row this offset, the image would be the odd mirror about z = -eps/2, i.e. the no-slip plane
//    moved eps/2 into the fluid; the deeper rows have (almost) none, so the shift is below
//    eps/2 and the velocity error below u_z(0) eps / 2 = (2 / sqrt(pi)) (g t / delta) eps / 2,
//    first order in dp / delta: 1.8 % of g t at dp = 5 mm, 3.5 % at dp = 10 mm.
// 2. (second order, opposite sign) The odd mirror v_w = -v_v is exact for a profile linear in z,
//    but under a body force u_zz(0) = -g / nu, which the odd mirror flips: the near-wall rows
//    feel a spurious forward forcing O(g) over ~h, a velocity error O(g h^2 / nu), relative
//    O((h / delta)^2). It makes the flow faster, against source 1, so it does not add to the
//    bound.
// Measured (this set-up, max over rows, always the first row, always too slow): 1.69 % of g t at
// dp = 10 mm, 1.25 % at 5 mm, 0.73 % at 2.5 mm (the last one run by hand: 4.4 min): first order
// asymptotically, pre-asymptotic at the coarse end where source 2 offsets source 1.
// Those figures are from the Shepard marker interpolation. With the linear-consistent marker
// weights (docs/theory.md) source 1 is gone (the marker reproduces a linear profile exactly):
// measured 0.82 % at dp = 10 mm, 0.31 % at 5 mm. The bound below is kept as it was (an upper
// bound still; it no longer describes the dominant error).

/// eps / dp: height above dp/2 of the Shepard centroid of the fluid lattice rows z = (k + 1/2) dp,
/// k >= 0, seen from a marker at dp/2 (Wendland C2, h = 1.3 dp); the larger of the two lattice
/// alignments in x (marker on a column, and midway between columns: the slab slides).
double first_marker_offset()
{
    const double h = 1.3;
    const auto w = [&](double r)
    {
        const double q = r / h;
        return q < 2 ? std::pow(1 - q / 2, 4) * (2 * q + 1) : 0.0;
    };
    double offset = 0;
    for (const double shift : {0.0, 0.5})
    {
        double sum = 0, sum_z = 0;
        for (int k = 0; k < 4; ++k)
            for (int i = -4; i <= 4; ++i)
            {
                const double z = k + 0.5, wi = w(std::hypot(i + shift, z - 0.5));
                sum += wi;
                sum_z += wi * z;
            }
        offset = std::max(offset, sum_z / sum - 0.5);
    }
    return offset;
}

/// Bound on max |u_sim - u_exact| / (g t), no-slip: u_z(0) eps / 2 / (g t).
double no_slip_tolerance(double dp)
{
    const double delta = std::sqrt(nu * end_time);
    return 2 / std::sqrt(M_PI) / delta * 0.5 * first_marker_offset() * dp;
}

} // namespace

TEST(WallShear, AnalyticProfileAgainstFiniteDifferences)
{
    const FdProfile fd = solve_navier_slip_fd(0.0, end_time);
    double worst = 0;
    for (std::size_t k = 0; k + 1 < fd.u.size(); ++k)
        worst = std::max(worst, std::abs(fd.u[k] - stokes_layer_u(k * fd.dz, fd.time)));
    EXPECT_LT(worst, 1e-4 * g * fd.time);
    EXPECT_NEAR(stokes_layer_u(0, fd.time), 0.0, 1e-15);
    EXPECT_NEAR(stokes_layer_u(1.0, fd.time), g * fd.time, 1e-12);
}

TEST(WallShear, NoSlipGivesStokesLayer)
{
    const Profile& p = profile(dp_fine, 0.0);
    expect_clean_run(p);
    const double error = no_slip_error(p);
    RecordProperty("no_slip_max_error_over_gt", std::to_string(error));
    std::printf("  no-slip max |u_sim - u_exact| = %.4f g t, bound u_z(0) eps/2 = %.4f g t "
                "(eps = %.3f dp)\n",
                error, no_slip_tolerance(dp_fine), first_marker_offset());
    EXPECT_LT(error, no_slip_tolerance(dp_fine));
    // Wall shear on the bed (Morris viscous pair terms, summed by the force measurement):
    // 2 rho g sqrt(nu t / pi) over the slab length. The force is the rate of change of the
    // momentum deficit; the no-slip plane shifted by s <= eps / 2 adds rho g t s to the deficit,
    // i.e. rho g s to the force: relative s / (2 sqrt(nu t / pi)) <= 1.4 % at dp = 5 mm. 5 %
    // leaves room for the free end faces, which cannot carry the shear and alter the layer over
    // ~delta (7 % of the slab length) at each end.
    EXPECT_NEAR(p.bed_fx_viscous, analytic_bed_force(p.time), 0.05 * analytic_bed_force(p.time));
}

TEST(WallShear, NoSlipErrorShrinksWithResolution)
{
    // The bound is first order in dp / delta: it holds at dp = 10 mm too, and the error must
    // fall when dp is halved. (Only "falls", not "halves": between 10 and 5 mm the second-order
    // source of opposite sign still offsets part of the first-order one; measured 1.69 % ->
    // 1.25 % -> 0.73 % of g t for dp = 10, 5, 2.5 mm.)
    const Profile& coarse = profile(dp_coarse, 0.0);
    const Profile& fine = profile(dp_fine, 0.0);
    expect_clean_run(coarse);
    const double e_coarse = no_slip_error(coarse), e_fine = no_slip_error(fine);
    RecordProperty("no_slip_error_dp10mm", std::to_string(e_coarse));
    EXPECT_LT(e_coarse, no_slip_tolerance(dp_coarse));
    EXPECT_LT(e_fine, e_coarse) << "errors " << e_coarse << " (dp 10 mm), " << e_fine
                                << " (dp 5 mm)";
}

TEST(WallShear, FreeSlipHasNoWallShear)
{
    const Profile& p = profile(dp_fine, 1.0);
    const Profile& no_slip = profile(dp_fine, 0.0);
    expect_clean_run(p);
    const double gt = g * p.time;
    // With v_w = M v_v the tangential wall velocity equals the marker's: a uniform flow has zero
    // discrete Laplacian and the Shepard marker interpolation reproduces it exactly, so the
    // profile is uniform up to round-off and pressure noise. 0.5 % of g t: the no-slip wall
    // layer is 94 % of g t deep at the first row, and still 0.8 % at z = 0.13 m.
    double worst = 0;
    for (std::size_t k = 0; k < p.z.size(); ++k)
        worst = std::max(worst, std::abs(p.u[k] - gt) / gt);
    RecordProperty("free_slip_max_deviation_over_gt", std::to_string(worst));
    EXPECT_LT(worst, 0.005);
    EXPECT_LT(std::abs(p.u.front() - p.u.back()), 0.005 * gt) << "deficit at the wall";
    // No wall shear: the bed's viscous force below 1 % of the no-slip one.
    EXPECT_LT(std::abs(p.bed_fx_viscous), 0.01 * std::abs(no_slip.bed_fx_viscous));
}

TEST(WallShear, BlendLiesBetweenNoSlipAndFreeSlip)
{
    const Profile& p0 = profile(dp_fine, 0.0);
    const Profile& ph = profile(dp_fine, 0.5);
    const Profile& p1 = profile(dp_fine, 1.0);
    expect_clean_run(ph);
    const double gt = g * ph.time;
    // Navier-slip brackets b = dp/2 and b = (wall_layers - 1/2) dp (header), computed by finite
    // differences, widened by the same discretisation tolerance as the no-slip profile.
    const FdProfile lo = solve_navier_slip_fd(0.5 * dp_fine, end_time);
    const FdProfile hi = solve_navier_slip_fd((wall_layers - 0.5) * dp_fine, end_time);
    const double tol = no_slip_tolerance(dp_fine) * gt;
    std::printf("  beta = 0.5 against Navier slip b = dp/2 and b = %.1f dp\n", wall_layers - 0.5);
    std::printf("  %8s %10s %10s %10s\n", "z [m]", "u_sim/gt", "b_lo/gt", "b_hi/gt");
    for (std::size_t k = 0; k < ph.z.size(); ++k)
    {
        const double z = ph.z[k];
        if (k < 12)
            std::printf("  %8.5f %10.5f %10.5f %10.5f\n", z, ph.u[k] / gt, lo.at(z) / gt,
                        hi.at(z) / gt);
        EXPECT_GE(ph.u[k], lo.at(z) - tol) << "row " << k << ", z = " << z;
        EXPECT_LE(ph.u[k], hi.at(z) + tol) << "row " << k << ", z = " << z;
        // Ordering (more slip, faster flow at every height: comparison principle), up to the
        // run-to-run noise of the particle solution, 0.1 % of g t.
        EXPECT_GE(ph.u[k], p0.u[k] - 0.001 * gt) << "row " << k << ", z = " << z;
        EXPECT_LE(ph.u[k], p1.u[k] + 0.001 * gt) << "row " << k << ", z = " << z;
    }
    // Clearly between the two limits at the wall, by more than the discretisation tolerance.
    EXPECT_GT(ph.u.front(), p0.u.front() + tol);
    EXPECT_LT(ph.u.front(), p1.u.front() - tol);
    // Wall shear in between too.
    EXPECT_GT(ph.bed_fx_viscous, std::abs(p1.bed_fx_viscous));
    EXPECT_LT(ph.bed_fx_viscous, p0.bed_fx_viscous);
}
