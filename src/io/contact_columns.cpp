#include "io/contact_columns.h"

#include <cstdint>
#include <type_traits>

namespace seedsim::io::h5 {

namespace {

constexpr const char* kGroup = "/contacts";

/// The columns' memory image: one contiguous array per column.
struct Buffers {
  std::vector<std::uint32_t> body_i, child_i, body_j, child_j;
  std::vector<double> point, normal_force, tangential_force, overlap;
  std::vector<int> branch;

  explicit Buffers(std::size_t c)
      : body_i(c),
        child_i(c),
        body_j(c),
        child_j(c),
        point(3 * c),
        normal_force(3 * c),
        tangential_force(3 * c),
        overlap(c),
        branch(c) {}
};

/// Copies one record into the buffers (Record const) or out of them (Record non-const): the
/// field list is written once for both directions.
template <class Record>
void transfer(Record& r, Buffers& b, std::size_t k) {
  auto move = [](auto& record_field, auto& buffer_field) {
    if constexpr (std::is_const_v<Record>)
      buffer_field = record_field;
    else
      record_field = buffer_field;
  };
  move(r.body_i, b.body_i[k]);
  move(r.child_i, b.child_i[k]);
  move(r.body_j, b.body_j[k]);
  move(r.child_j, b.child_j[k]);
  for (std::size_t a = 0; a < 3; ++a) {
    move(r.point[a], b.point[3 * k + a]);
    move(r.normal_force[a], b.normal_force[3 * k + a]);
    move(r.tangential_force[a], b.tangential_force[3 * k + a]);
  }
  move(r.overlap, b.overlap[k]);
  move(r.branch, b.branch[k]);
}

/// Calls f(column, memory type, buffer data) for every column, in file order.
template <class Columns, class F>
void for_each_column(Columns& c, Buffers& b, F f) {
  f(c.body_i, H5T_NATIVE_UINT32, b.body_i.data());
  f(c.child_i, H5T_NATIVE_UINT32, b.child_i.data());
  f(c.body_j, H5T_NATIVE_UINT32, b.body_j.data());
  f(c.child_j, H5T_NATIVE_UINT32, b.child_j.data());
  f(c.point, H5T_NATIVE_DOUBLE, b.point.data());
  f(c.normal_force, H5T_NATIVE_DOUBLE, b.normal_force.data());
  f(c.tangential_force, H5T_NATIVE_DOUBLE, b.tangential_force.data());
  f(c.overlap, H5T_NATIVE_DOUBLE, b.overlap.data());
  f(c.branch, H5T_NATIVE_INT, b.branch.data());
}

/// Calls f(column, name, file type, row shape, unit) for every column, in file order: the
/// file layout of /contacts, stated once for creating and for opening.
template <class F>
void for_each_layout(ContactColumns& c, F f) {
  f(c.body_i, "body_i", H5T_STD_U32LE, {}, "");
  f(c.child_i, "child_i", H5T_STD_U32LE, {}, "");
  f(c.body_j, "body_j", H5T_STD_U32LE, {}, "");
  f(c.child_j, "child_j", H5T_STD_U32LE, {}, "");
  f(c.point, "point", H5T_IEEE_F64LE, {3}, "m");
  f(c.normal_force, "normal_force", H5T_IEEE_F64LE, {3}, "N");
  f(c.tangential_force, "tangential_force", H5T_IEEE_F64LE, {3}, "N");
  f(c.overlap, "overlap", H5T_IEEE_F64LE, {}, "m");
  f(c.branch, "branch", H5T_STD_I32LE, {}, "");
}

}  // namespace

std::vector<Column*> ContactColumns::all() {
  return {&body_i,       &child_i,          &body_j,  &child_j, &point,
          &normal_force, &tangential_force, &overlap, &branch};
}

void ContactColumns::create(hid_t group, hsize_t chunk_rows, const std::filesystem::path& file) {
  for_each_layout(*this, [&](Column& column, const char* name, hid_t file_type,
                             std::vector<hsize_t> inner, const char* unit) {
    column = create_column(
        group, kGroup, name,
        {file_type, std::move(inner), chunk_rows, 0, nullptr, H5I_INVALID_HID, unit, true}, file);
  });
}

void ContactColumns::open(hid_t group, const std::filesystem::path& file) {
  for_each_layout(*this, [&](Column& column, const char* name, hid_t, std::vector<hsize_t>,
                             const char*) { column = open_column(group, kGroup, name, file); });
}

void ContactColumns::write(hsize_t first, std::span<const ContactRecord> records,
                           const std::filesystem::path& file) {
  Buffers b(records.size());
  for (std::size_t k = 0; k < records.size(); ++k) transfer(records[k], b, k);
  for_each_column(*this, b, [&](Column& column, hid_t mem_type, const void* data) {
    write_rows(column, first, records.size(), mem_type, data, file);
  });
}

std::vector<ContactRecord> ContactColumns::read(hsize_t first, std::size_t count,
                                                const std::filesystem::path& file) const {
  Buffers b(count);
  for_each_column(*this, b, [&](const Column& column, hid_t mem_type, void* data) {
    read_rows(column, first, count, mem_type, data, file);
  });
  std::vector<ContactRecord> out(count);
  for (std::size_t k = 0; k < count; ++k) transfer(out[k], b, k);
  return out;
}

}  // namespace seedsim::io::h5
