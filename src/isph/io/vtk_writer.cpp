// io: VTK XML unstructured grid with raw appended binary data, and the .pvd collection.
#include "isph/io/vtk_writer.hpp"

#include "isph/core/error.hpp"
#include "isph/io/files.hpp"

#include <bit>
#include <cmath>
#include <deque>
#include <set>
#include <string_view>
#include <utility>

namespace isph::io
{

namespace
{

/// The byte order the arrays are written in (the machine's own; VTK swaps on reading).
constexpr const char* byte_order =
    std::endian::native == std::endian::big ? "BigEndian" : "LittleEndian";

/// `text` escaped for an XML attribute value.
std::string xml_escape(const std::string& text)
{
    std::string out;
    out.reserve(text.size());
    for (const char c : text)
    {
        switch (c)
        {
        case '&':
            out += "&amp;";
            break;
        case '<':
            out += "&lt;";
            break;
        case '>':
            out += "&gt;";
            break;
        case '"':
            out += "&quot;";
            break;
        case '\'':
            out += "&apos;";
            break;
        default:
            out += c;
        }
    }
    return out;
}

/// The appended-data section: blocks of a UInt64 byte count followed by the bytes. The bytes
/// are not copied: each block points at the caller's array (which must outlive the write), so a
/// frame costs no second copy of the particle data in memory.
class AppendedData
{
public:
    /// Append one array; returns its offset (from the byte after '_'), as the XML needs it.
    template <typename T> std::size_t add(const T* data, std::size_t count)
    {
        const std::size_t offset = size_;
        sizes_.push_back(count * sizeof(T));
        parts_.emplace_back(reinterpret_cast<const char*>(&sizes_.back()), sizeof(std::uint64_t));
        parts_.emplace_back(reinterpret_cast<const char*>(data), count * sizeof(T));
        size_ += sizeof(std::uint64_t) + count * sizeof(T);
        return offset;
    }
    const std::vector<std::string_view>& parts() const { return parts_; }

private:
    std::deque<std::uint64_t> sizes_; // a deque: the views into it stay valid as it grows
    std::vector<std::string_view> parts_;
    std::size_t size_ = 0;
};

/// The `<DataArray .../>` element of one appended array.
std::string data_array(const char* type, const std::string& name, int components,
                       std::size_t offset)
{
    std::string s = "<DataArray type=\"" + std::string(type) + "\"";
    if (!name.empty())
        s += " Name=\"" + xml_escape(name) + "\"";
    if (components != 1)
        s += " NumberOfComponents=\"" + std::to_string(components) + "\"";
    return s + " format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
}

/// Check a field against the point count; throws isph::Error naming the file and field.
void validate(const std::string& path, const VtkField& field, std::size_t points)
{
    const auto fail = [&](const std::string& reason)
    { throw Error("cannot write " + path + ": field '" + field.name + "': " + reason); };
    if (field.name.empty())
        fail("empty name");
    if (field.components < 1)
        fail("NumberOfComponents " + std::to_string(field.components) + " < 1");
    const std::size_t expected = points * static_cast<std::size_t>(field.components);
    const int filled =
        int(!field.float64.empty()) + int(!field.int32.empty()) + int(!field.uint8.empty());
    if (filled > 1)
        fail("more than one of float64, int32, uint8 holds data");
    const std::size_t size = field.float64.size() + field.int32.size() + field.uint8.size();
    if (size != expected)
        fail(std::to_string(size) + " values, expected " + std::to_string(points) + " points x " +
             std::to_string(field.components) + " components = " + std::to_string(expected));
}

} // namespace

void write_vtu(const std::string& path, const std::vector<double>& points,
               const std::vector<VtkField>& fields)
{
    if (points.size() % 3 != 0)
        throw Error("cannot write " + path + ": " + std::to_string(points.size()) +
                    " point coordinates, not a multiple of 3");
    const std::size_t n = points.size() / 3;
    std::set<std::string> names;
    for (const VtkField& field : fields)
    {
        validate(path, field, n);
        if (!names.insert(field.name).second)
            throw Error("cannot write " + path + ": field '" + field.name + "' given twice");
    }

    AppendedData data;
    std::string point_data;
    for (const VtkField& field : fields)
    {
        // With zero points every vector is empty; such a field is written as Float64.
        if (!field.int32.empty())
            point_data += data_array("Int32", field.name, field.components,
                                     data.add(field.int32.data(), field.int32.size()));
        else if (!field.uint8.empty())
            point_data += data_array("UInt8", field.name, field.components,
                                     data.add(field.uint8.data(), field.uint8.size()));
        else
            point_data += data_array("Float64", field.name, field.components,
                                     data.add(field.float64.data(), field.float64.size()));
    }
    const std::size_t points_offset = data.add(points.data(), points.size());

    // One VTK_VERTEX cell per point, so that ParaView renders the points.
    // (Two arrays: the appended blocks point at them until the file is written.)
    std::vector<std::int64_t> ids(n), ends(n);
    for (std::size_t i = 0; i < n; ++i)
    {
        ids[i] = static_cast<std::int64_t>(i);
        ends[i] = static_cast<std::int64_t>(i) + 1;
    }
    const std::size_t connectivity_offset = data.add(ids.data(), n);
    const std::size_t offsets_offset = data.add(ends.data(), n);
    const std::vector<std::uint8_t> types(n, 1);
    const std::size_t types_offset = data.add(types.data(), n);

    const std::string count = std::to_string(n);
    std::string xml;
    xml += "<?xml version=\"1.0\"?>\n";
    xml += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"" +
           std::string(byte_order) + "\" header_type=\"UInt64\">\n";
    xml += "<UnstructuredGrid>\n";
    xml += "<Piece NumberOfPoints=\"" + count + "\" NumberOfCells=\"" + count + "\">\n";
    xml += "<PointData>\n" + point_data + "</PointData>\n";
    xml += "<Points>\n" + data_array("Float64", "", 3, points_offset) + "</Points>\n";
    xml += "<Cells>\n";
    xml += data_array("Int64", "connectivity", 1, connectivity_offset);
    xml += data_array("Int64", "offsets", 1, offsets_offset);
    xml += data_array("UInt8", "types", 1, types_offset);
    xml += "</Cells>\n";
    xml += "</Piece>\n";
    xml += "</UnstructuredGrid>\n";
    xml += "<AppendedData encoding=\"raw\">\n_";
    const std::string tail = "\n</AppendedData>\n</VTKFile>\n";
    std::vector<std::string_view> parts{xml};
    parts.insert(parts.end(), data.parts().begin(), data.parts().end());
    parts.emplace_back(tail);
    write_file_atomic(path, parts);
}

PvdSeries::PvdSeries(std::string path) : path_(std::move(path)) {}

void PvdSeries::add(double time, const std::string& relative_file)
{
    if (!std::isfinite(time))
        throw Error("cannot write " + path_ + ": time " + format_number(time) + " for " +
                    relative_file + " is not finite");
    entries_.emplace_back(time, relative_file);
    try
    {
        write();
    }
    catch (...)
    {
        entries_.pop_back(); // keep the series as it is on disk
        throw;
    }
}

void PvdSeries::write() const
{
    std::string xml = "<?xml version=\"1.0\"?>\n";
    xml += "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"" + std::string(byte_order) +
           "\">\n";
    xml += "<Collection>\n";
    for (const auto& [time, file] : entries_)
        xml += "<DataSet timestep=\"" + format_number(time) + "\" group=\"\" part=\"0\" file=\"" +
               xml_escape(file) + "\"/>\n";
    xml += "</Collection>\n";
    xml += "</VTKFile>\n";
    write_file_atomic(path_, xml);
}

} // namespace isph::io
