// linsolve: binary dump and load of a linear system (debug and benchmark aid).
#include "isph/linsolve/system_io.hpp"

#include "isph/core/error.hpp"

#include <cstdint>
#include <cstring>
#include <fstream>

namespace isph::linsolve
{
namespace
{

constexpr char magic[8] = {'I', 'S', 'P', 'H', 'S', 'Y', 'S', '2'}; // 2: 32-bit columns

template <class T, class A> void put(std::ofstream& out, const std::vector<T, A>& v)
{
    out.write(reinterpret_cast<const char*>(v.data()),
              static_cast<std::streamsize>(v.size() * sizeof(T)));
}

template <class T, class A> void get(std::ifstream& in, std::vector<T, A>& v, std::int64_t n)
{
    v.resize(static_cast<std::size_t>(n));
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

} // namespace

void write_system(const std::string& path, CsrMatrixRef a, const std::vector<Real>& b,
                  const std::vector<Real>& x0)
{
    std::ofstream out(path, std::ios::binary);
    const std::int64_t header[2] = {a.rows(), a.nonzeros()};
    out.write(magic, sizeof magic);
    out.write(reinterpret_cast<const char*>(header), sizeof header);
    a.visit(
        [&](const auto& m)
        {
            put(out, m.offsets);
            put(out, m.cols);
            put(out, std::vector<Real>(m.values.begin(), m.values.end()));
        });
    put(out, b);
    put(out, x0);
    if (!out)
        throw Error("cannot write " + path);
}

LinearSystem read_system(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    char m[8] = {};
    std::int64_t header[2] = {-1, -1};
    in.read(m, sizeof m);
    in.read(reinterpret_cast<char*>(header), sizeof header);
    if (!in || std::memcmp(m, magic, sizeof magic) != 0 || header[0] < 0 || header[1] < 0)
        throw Error("cannot read " + path + ": not a linear-system file");
    LinearSystem s;
    s.a.rows = s.a.columns = header[0];
    get(in, s.a.offsets, header[0] + 1);
    get(in, s.a.cols, header[1]);
    get(in, s.a.values, header[1]);
    get(in, s.b, header[0]);
    get(in, s.x0, header[0]);
    if (!in)
        throw Error("cannot read " + path + ": truncated");
    return s;
}

} // namespace isph::linsolve
