#include "StateFile.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <ctime>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "Hash.hpp"

namespace healdem {

namespace {
const char kMagic[8] = {'H', 'E', 'A', 'L', 'D', 'E', 'M', '\n'};
enum : std::uint8_t { kReal = 1, kInteger = 2, kBytes = 3 };

template <class T>
void put(std::string& b, T v) {
    b.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
T get(const std::string& b, std::size_t at) {
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    return v;
}
// Temporaries `path.tmp.<pid>` left by a save that was killed mid-write: those whose process is
// gone and that are older than kStaleAge are removed (a live process may be writing its own, also
// one on another host sharing the folder, whose pid means nothing here: a save takes seconds).
constexpr time_t kStaleAge = 600;  // [s]
void removeStaleTemporaries(const std::string& path) {
    const std::size_t slash = path.rfind('/');
    const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
    const std::string prefix = (slash == std::string::npos ? path : path.substr(slash + 1)) + ".tmp.";
    DIR* d = ::opendir(dir.c_str());
    if (!d) return;
    std::vector<std::string> stale;
    while (const dirent* e = ::readdir(d)) {
        const std::string name = e->d_name;
        if (name.compare(0, prefix.size(), prefix) != 0 || name.size() == prefix.size()) continue;
        const std::string digits = name.substr(prefix.size());
        if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
        const pid_t pid = static_cast<pid_t>(std::stol(digits));
        const std::string file = dir + "/" + name;
        struct stat st;
        if (pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH && ::stat(file.c_str(), &st) == 0 &&
            st.st_mtime < ::time(nullptr) - kStaleAge)
            stale.push_back(file);
    }
    ::closedir(d);
    for (const std::string& f : stale) ::unlink(f.c_str());
}
}  // namespace

// ---- writing ----------------------------------------------------------------------------------

void StateWriter::field(const std::string& name, std::uint8_t type, const void* data, std::size_t count,
                        std::size_t width) {
    put<std::uint16_t>(buf_, static_cast<std::uint16_t>(name.size()));
    buf_ += name;
    put<std::uint8_t>(buf_, type);
    put<std::uint64_t>(buf_, count);
    if (count) buf_.append(static_cast<const char*>(data), count * width);
}

void StateWriter::text(const std::string& name, const std::string& s) { bytes(name, s.data(), s.size()); }
void StateWriter::reals(const std::string& name, const Real* v, std::size_t n) { field(name, kReal, v, n, sizeof(Real)); }
void StateWriter::integers(const std::string& name, const std::int64_t* v, std::size_t n) {
    field(name, kInteger, v, n, sizeof(std::int64_t));
}
void StateWriter::bytes(const std::string& name, const void* v, std::size_t n) { field(name, kBytes, v, n, 1); }

void StateWriter::writeFile(const std::string& path) const {
    std::string out(kMagic, sizeof kMagic);
    put<std::uint32_t>(out, kStateFormatVersion);
    put<std::uint64_t>(out, buf_.size());
    out += buf_;
    put<std::uint64_t>(out, fnv1a(out.data(), out.size()));

    removeStaleTemporaries(path);
    const std::string tmp = path + ".tmp." + std::to_string(::getpid());
    auto sysFail = [&](const std::string& what) {
        const std::string msg = "cannot write state file " + path + ": " + what + ": " + std::strerror(errno);
        ::unlink(tmp.c_str());
        throw std::runtime_error(msg);
    };
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) sysFail("open " + tmp);
    std::size_t done = 0;
    while (done < out.size()) {
        const ssize_t n = ::write(fd, out.data() + done, out.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            ::close(fd);
            sysFail("write");
        }
        done += static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) {
        ::close(fd);
        sysFail("fsync");
    }
    if (::close(fd) != 0) sysFail("close");
    if (::rename(tmp.c_str(), path.c_str()) != 0) sysFail("rename");
}

// ---- reading ----------------------------------------------------------------------------------

void StateReader::fail(const std::string& what) const {
    throw std::runtime_error("state file " + path_ + " refused: " + what);
}

namespace {
// Reads up to n bytes at the file's position into out; returns how many it read.
std::size_t readSome(int fd, char* out, std::size_t n) {
    std::size_t done = 0;
    while (done < n) {
        const ssize_t k = ::read(fd, out + done, n - done);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) break;
        done += static_cast<std::size_t>(k);
    }
    return done;
}
}  // namespace

StateReader::StateReader(const std::string& path) : path_(path) {
    // The header is read and checked against the file's size before the body is read: what is
    // allocated is the size of a regular file that announces it, never what a device, a pipe or a
    // lying header would give (opened without blocking: a FIFO without a writer is refused too).
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error("state file " + path + ": cannot open: " + std::strerror(errno));
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    struct stat st;
    if (::fstat(fd, &st) != 0) throw std::runtime_error("state file " + path + ": cannot stat: " + std::strerror(errno));
    if (S_ISDIR(st.st_mode))
        throw std::runtime_error("state file " + path + ": is a directory, not a state file (give the path of a "
                                 "file written by Scene.save)");
    if (!S_ISREG(st.st_mode))
        fail("not a regular file (a device, a pipe or a socket): give the path of a file written by Scene.save");
    const std::size_t size = static_cast<std::size_t>(st.st_size);
    const std::size_t head = sizeof kMagic + 4 + 8;
    buf_.resize(std::min(size, head));
    buf_.resize(readSome(fd, buf_.data(), buf_.size()));
    if (buf_.size() < sizeof kMagic || std::memcmp(buf_.data(), kMagic, sizeof kMagic) != 0)
        fail("not a healdem state file (bad magic)");
    if (buf_.size() < head || size < head + 8) fail("truncated (" + std::to_string(size) + " bytes)");
    version_ = get<std::uint32_t>(buf_, sizeof kMagic);
    if (version_ < 1 || version_ > kStateFormatVersion)
        fail("format version " + std::to_string(version_) + ", this healdem reads versions 1 to " +
             std::to_string(kStateFormatVersion));
    const auto body = get<std::uint64_t>(buf_, sizeof kMagic + 4);
    if (body != size - head - 8)  // no overflow: size >= head + 8
        fail("truncated or padded: " + std::to_string(size) + " bytes, the header announces " +
             (body > UINT64_MAX - head - 8 ? "more than 2^64" : std::to_string(head + body + 8)));
    buf_.resize(size);
    const std::size_t got = head + readSome(fd, buf_.data() + head, size - head);
    if (got != size)
        fail("truncated while it was read (" + std::to_string(got) + " of " + std::to_string(size) +
             " bytes): is another process writing it?");
    if (get<std::uint64_t>(buf_, head + body) != fnv1a(buf_.data(), head + body))
        fail("checksum mismatch (the file is corrupt)");
    pos_ = head;
    end_ = head + body;
}

const char* StateReader::field(const std::string& name, std::uint8_t type, std::size_t width, std::size_t& count) {
    if (pos_ + 2 > end_) fail("ends before field '" + name + "'");
    const auto len = get<std::uint16_t>(buf_, pos_);
    if (pos_ + 2 + len + 9 > end_) fail("ends inside the field after '" + name + "'");
    const std::string found = buf_.substr(pos_ + 2, len);
    if (found != name) fail("expected field '" + name + "', found '" + found + "'");
    pos_ += 2 + len;
    const auto t = get<std::uint8_t>(buf_, pos_);
    if (t != type) fail("field '" + name + "' has type " + std::to_string(t) + ", expected " + std::to_string(type));
    const auto n = get<std::uint64_t>(buf_, pos_ + 1);
    pos_ += 9;
    if (n > (end_ - pos_) / width) fail("field '" + name + "' is longer than the file");
    count = static_cast<std::size_t>(n);
    const char* data = buf_.data() + pos_;
    pos_ += count * width;
    return data;
}

std::vector<Real> StateReader::reals(const std::string& name) {
    std::size_t n;
    const char* d = field(name, kReal, sizeof(Real), n);
    std::vector<Real> v(n);
    if (n) std::memcpy(v.data(), d, n * sizeof(Real));
    return v;
}

std::vector<std::int64_t> StateReader::integers(const std::string& name) {
    std::size_t n;
    const char* d = field(name, kInteger, sizeof(std::int64_t), n);
    std::vector<std::int64_t> v(n);
    if (n) std::memcpy(v.data(), d, n * sizeof(std::int64_t));
    return v;
}

std::vector<std::uint8_t> StateReader::bytes(const std::string& name) {
    std::size_t n;
    const char* d = field(name, kBytes, 1, n);
    return std::vector<std::uint8_t>(d, d + n);
}

std::string StateReader::text(const std::string& name) {
    const auto b = bytes(name);
    return std::string(b.begin(), b.end());
}

Real StateReader::real(const std::string& name) {
    const auto v = reals(name);
    if (v.size() != 1) fail("field '" + name + "' should hold one number");
    return v[0];
}

std::int64_t StateReader::integer(const std::string& name) {
    const auto v = integers(name);
    if (v.size() != 1) fail("field '" + name + "' should hold one integer");
    return v[0];
}

std::vector<Vector3r> StateReader::vectors(const std::string& name) {
    const auto v = reals(name);
    if (v.size() % 3) fail("field '" + name + "' should hold 3-vectors");
    std::vector<Vector3r> out(v.size() / 3);
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = Vector3r(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    return out;
}

bool StateReader::next(const std::string& name) const {
    if (pos_ + 2 > end_) return false;
    const auto len = get<std::uint16_t>(buf_, pos_);
    return pos_ + 2 + len <= end_ && buf_.compare(pos_ + 2, len, name) == 0 && len == name.size();
}

std::string StateReader::nextName() const {
    if (pos_ + 2 > end_) return "";
    const auto len = get<std::uint16_t>(buf_, pos_);
    return pos_ + 2 + len <= end_ ? buf_.substr(pos_ + 2, len) : "";
}

void StateReader::expectEnd() {
    if (pos_ != end_) fail(std::to_string(end_ - pos_) + " unread bytes after the last field");
}

}  // namespace healdem
