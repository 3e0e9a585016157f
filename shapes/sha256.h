#pragma once
// SHA-256 (FIPS 180-4) of a file's bytes: the clump file records the hash of the mesh it was
// made from, so a stale clump (mesh edited afterwards) can be detected.
#include <filesystem>
#include <string>

namespace seedsim::shapes {

std::string sha256_hex(const std::string& bytes);
/// Throws seedsim::InputError if the file cannot be read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace seedsim::shapes
