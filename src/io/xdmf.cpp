#include "io/xdmf.h"

#include <charconv>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "common/error.h"

namespace seedsim::io::detail {

namespace {

std::string number(double v) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

std::string number(std::uint64_t v) {
  return std::to_string(v);
}

std::string escaped(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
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

struct Writer {
  const XdmfLayout& layout;
  std::string out;
  std::string h5;  // escaped file name

  void line(int indent, const std::string& text) {
    out.append(static_cast<std::size_t>(indent) * 2, ' ');
    out += text;
    out += '\n';
  }

  std::string dims(const std::vector<std::uint64_t>& d) {
    std::string s;
    for (std::size_t i = 0; i < d.size(); ++i) s += (i ? " " : "") + number(d[i]);
    return s;
  }

  // A whole dataset.
  void data_item(int indent, const std::string& dataset, const std::vector<std::uint64_t>& d,
                 const std::string& number_type, int precision) {
    line(indent, "<DataItem Dimensions=\"" + dims(d) + "\" NumberType=\"" + number_type +
                     "\" Precision=\"" + std::to_string(precision) + "\" Format=\"HDF\">" + h5 +
                     ":" + dataset + "</DataItem>");
  }

  // Rows [first, first + count) along dimension 0 of a dataset of shape `full`.
  void slab(int indent, const std::string& dataset, const std::vector<std::uint64_t>& full,
            std::uint64_t first, std::uint64_t count, const std::string& number_type, int precision,
            bool drop_first) {
    // Per-frame slabs of (F, N, k) arrays drop the time dimension; contact slabs keep theirs.
    std::vector<std::uint64_t> counts = full;
    counts[0] = count;
    std::vector<std::uint64_t> result = counts;
    if (drop_first && full.size() > 1) result.erase(result.begin());
    std::string start = number(first);
    std::string stride = "1";
    for (std::size_t i = 1; i < full.size(); ++i) {
      start += " 0";
      stride += " 1";
    }
    line(indent, "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" + dims(result) +
                     "\" Type=\"HyperSlab\">");
    line(indent + 1, "<DataItem Dimensions=\"3 " + std::to_string(full.size()) +
                         "\" Format=\"XML\">" + start + " " + stride + " " + dims(counts) +
                         "</DataItem>");
    data_item(indent + 1, dataset, full, number_type, precision);
    line(indent, "</DataItem>");
  }

  void attribute_open(int indent, const std::string& name, const std::string& type) {
    line(indent,
         "<Attribute Name=\"" + name + "\" AttributeType=\"" + type + "\" Center=\"Node\">");
  }

  void polyvertex(int indent, std::uint64_t points) {
    line(indent, "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + number(points) +
                     "\" NodesPerElement=\"1\"/>");
  }

  void frame_vector(int indent, const std::string& name, const std::string& type,
                    const std::string& dataset, std::uint64_t count, std::uint64_t width,
                    std::uint64_t frame) {
    attribute_open(indent, name, type);
    slab(indent + 1, dataset, {layout.frame_extent, count, width}, frame, 1, "Float", 8, true);
    line(indent, "</Attribute>");
  }

  void static_scalar(int indent, const std::string& name, const std::string& dataset,
                     std::uint64_t count, const std::string& number_type, int precision) {
    attribute_open(indent, name, "Scalar");
    data_item(indent + 1, dataset, {count}, number_type, precision);
    line(indent, "</Attribute>");
  }

  void spheres() {
    const std::uint64_t m = layout.spheres;
    temporal("spheres", [&](std::size_t f) {
      polyvertex(4, m);
      line(4, "<Geometry GeometryType=\"XYZ\">");
      slab(5, "/frames/sphere_position", {layout.frame_extent, m, 3}, f, 1, "Float", 8, true);
      line(4, "</Geometry>");
      static_scalar(4, "radius", "/bodies/sphere_radius", m, "Float", 8);
      static_scalar(4, "body", "/bodies/sphere_body", m, "Int", 4);
    });
  }

  void bodies() {
    const std::uint64_t n = layout.bodies;
    temporal("bodies", [&](std::size_t f) {
      polyvertex(4, n);
      line(4, "<Geometry GeometryType=\"XYZ\">");
      slab(5, "/frames/position", {layout.frame_extent, n, 3}, f, 1, "Float", 8, true);
      line(4, "</Geometry>");
      frame_vector(4, "velocity", "Vector", "/frames/velocity", n, 3, f);
      frame_vector(4, "angular_velocity", "Vector", "/frames/angular_velocity", n, 3, f);
      // Four components: "Matrix" is the XDMF attribute type that carries a row of any width.
      frame_vector(4, "orientation", "Matrix", "/frames/orientation", n, 4, f);
      static_scalar(4, "type", "/bodies/type", n, "Int", 4);
      static_scalar(4, "mass", "/bodies/mass", n, "Float", 8);
      static_scalar(4, "bounding_radius", "/bodies/bounding_radius", n, "Float", 8);
    });
  }

  void contacts() {
    const std::uint64_t c_all = layout.contact_extent;
    // XDMF has no empty grid that every reader accepts: frames without contacts are left out.
    auto has_contacts = [&](std::size_t f) {
      return layout.contact_offsets[f + 1] > layout.contact_offsets[f];
    };
    temporal(
        "contacts",
        [&](std::size_t f) {
          const auto first = static_cast<std::uint64_t>(layout.contact_offsets[f]);
          const auto count = static_cast<std::uint64_t>(layout.contact_offsets[f + 1]) - first;
          polyvertex(4, count);
          line(4, "<Geometry GeometryType=\"XYZ\">");
          slab(5, "/contacts/point", {c_all, 3}, first, count, "Float", 8, false);
          line(4, "</Geometry>");
          for (const char* name : {"normal_force", "tangential_force"}) {
            attribute_open(4, name, "Vector");
            slab(5, std::string("/contacts/") + name, {c_all, 3}, first, count, "Float", 8, false);
            line(4, "</Attribute>");
          }
          attribute_open(4, "overlap", "Scalar");
          slab(5, "/contacts/overlap", {c_all}, first, count, "Float", 8, false);
          line(4, "</Attribute>");
          attribute_open(4, "branch", "Scalar");
          slab(5, "/contacts/branch", {c_all}, first, count, "Int", 4, false);
          line(4, "</Attribute>");
        },
        has_contacts);
  }

  /// A temporal collection `name` with one uniform grid per frame (named name_<frame>, with its
  /// time); frame(f) writes the grid's content. Frames for which keep(f) is false are left out.
  template <class Frame, class Keep = bool (*)(std::size_t)>
  void temporal(
      const std::string& name, Frame frame, Keep keep = [](std::size_t) { return true; }) {
    line(2, "<Grid Name=\"" + name + "\" GridType=\"Collection\" CollectionType=\"Temporal\">");
    for (std::size_t f = 0; f < layout.times.size(); ++f) {
      if (!keep(f)) continue;
      line(3, "<Grid Name=\"" + name + "_" + std::to_string(f) + "\" GridType=\"Uniform\">");
      line(4, "<Time Value=\"" + number(layout.times[f]) + "\"/>");
      frame(f);
      line(3, "</Grid>");
    }
    line(2, "</Grid>");
  }
};

}  // namespace

std::string xdmf_text(const XdmfLayout& layout) {
  if (layout.contacts && layout.contact_offsets.size() != layout.times.size() + 1)
    throw std::logic_error("xdmf_text: contact offsets do not match the frames");
  Writer w{layout, {}, escaped(layout.h5_file_name)};
  w.line(0, "<?xml version=\"1.0\" encoding=\"utf-8\"?>");
  w.line(0, "<!-- Written by seedsim; open in ParaView with the Xdmf3 reader. Data live in " +
                w.h5 + ". -->");
  w.line(0, "<Xdmf Version=\"3.0\">");
  w.line(1, "<Domain>");
  if (layout.spheres > 0) w.spheres();
  w.bodies();
  if (layout.contacts) w.contacts();
  w.line(1, "</Domain>");
  w.line(0, "</Xdmf>");
  return w.out;
}

void write_xdmf_atomically(const std::filesystem::path& path, const XdmfLayout& layout) {
  const std::string text = xdmf_text(layout);
  std::filesystem::path temp = path;
  temp += ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(temp, "cannot create the XDMF file");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();
    if (!out) throw InputError(temp, "cannot write the XDMF file");
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) throw InputError(path, "cannot rename " + temp.string() + " to it: " + ec.message());
}

}  // namespace seedsim::io::detail
