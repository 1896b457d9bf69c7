// State files: the complete state of a scene (particles, materials, walls and their modes,
// contact history, engines and their parameters, time, step) in a binary, self-describing format
// that is read without executing anything (doc/state-format.md). Every field is stored bit-exact
// and named, the whole file is covered by a checksum, and writes are atomic (temporary file,
// fsync, rename), so a file on disk is always complete.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "Math.hpp"

namespace healdem {

class Scene;

// Version 2: parameters stored by name (FieldState.hpp). Version 1 files still load.
constexpr std::uint32_t kStateFormatVersion = 2;

class StateWriter {
public:
    void real(const std::string& name, Real v) { reals(name, &v, 1); }
    void integer(const std::string& name, std::int64_t v) { integers(name, &v, 1); }
    void text(const std::string& name, const std::string& s);
    void reals(const std::string& name, const Real* v, std::size_t n);
    void integers(const std::string& name, const std::int64_t* v, std::size_t n);
    void bytes(const std::string& name, const void* v, std::size_t n);
    void reals(const std::string& name, const std::vector<Real>& v) { reals(name, v.data(), v.size()); }
    void integers(const std::string& name, const std::vector<std::int64_t>& v) { integers(name, v.data(), v.size()); }
    void vectors(const std::string& name, const std::vector<Vector3r>& v) { reals(name, v.empty() ? nullptr : v[0].data(), 3 * v.size()); }
    // Header, checksum, atomic write.
    void writeFile(const std::string& path) const;

private:
    void field(const std::string& name, std::uint8_t type, const void* data, std::size_t count, std::size_t width);
    std::string buf_;
};

class StateReader {
public:
    // Reads and verifies the whole file (magic, version, size, checksum); throws
    // std::runtime_error naming the file and what is wrong.
    explicit StateReader(const std::string& path);
    Real real(const std::string& name);
    std::int64_t integer(const std::string& name);
    std::string text(const std::string& name);
    std::vector<Real> reals(const std::string& name);
    std::vector<std::int64_t> integers(const std::string& name);
    std::vector<std::uint8_t> bytes(const std::string& name);
    std::vector<Vector3r> vectors(const std::string& name);
    bool next(const std::string& name) const;  // whether the next field is `name` (optional fields)
    std::string nextName() const;               // the next field's name ("" at the end)
    std::uint32_t version() const { return version_; }  // the file's format version
    void expectEnd();
    const std::string& path() const { return path_; }
    [[noreturn]] void fail(const std::string& what) const;

private:
    const char* field(const std::string& name, std::uint8_t type, std::size_t width, std::size_t& count);
    std::string path_, buf_;
    std::size_t pos_ = 0, end_ = 0;
    std::uint32_t version_ = 0;
};

void saveState(const Scene& scene, const std::string& path);
std::unique_ptr<Scene> loadState(const std::string& path);

}  // namespace healdem
