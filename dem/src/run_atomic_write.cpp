// A commit's write-then-rename (run_driver.hpp, write_atomically): the new file is written as
// PATH.tmp, flushed, fsync'ed and renamed over PATH, then the directory is fsync'ed, so a crash
// or SIGKILL at any moment leaves the previous checkpoint or the new one, never a torn file.
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <system_error>

#include "chute/common/error.hpp"
#include "run_driver.hpp"

namespace chute::dem::driver {
namespace {

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

} // namespace

void write_atomically(const std::string& path,
                      const std::function<void(const h5::Handle&, const std::string&)>& write) {
  namespace fs = std::filesystem;
  const std::string tmp = path + ".tmp";
  {
    h5::Quiet quiet;
    h5::Handle f = h5::create_file(tmp);
    write(f, tmp);
    if (H5Fflush(f.id(), H5F_SCOPE_GLOBAL) < 0)
      throw RunError("cannot flush '" + tmp + "' (disk full?)");
  }
  fsync_path(tmp, false);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw RunError("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  fsync_path(dir.string(), true);
}

} // namespace chute::dem::driver
