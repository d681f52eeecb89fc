// dymesh C++ example: decodes a .dym file with the C API from C++17 (RAII
// around the caller-owned memory) and prints its counts, the first triangles
// and the first vertices of a frame. Build (see docs/c-api.md):
//
//   cargo build --release -p dymesh-ffi
//   cmake -S examples/cpp -B target/example-cpp && cmake --build target/example-cpp
//   target/example-cpp/decode tests/vectors/tube-cube-clusters4.dym 5
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "dymesh.h"

namespace {

void check(dymesh_result r, const char *what) {
  if (r != DYMESH_OK) {
    std::string message(dymesh_error_message(r, nullptr, 0), '\0');
    dymesh_error_message(r, message.data(), message.size());
    message.pop_back();  // the NUL
    throw std::runtime_error(std::string(what) + ": " + message);
  }
}

// A decoder with everything it points into: the file, the working memory and
// the handle's storage. Not copyable or movable: the handle points into them.
class Mesh {
 public:
  explicit Mesh(std::vector<uint8_t> bytes) : file_(std::move(bytes)) {
    check(dymesh_info_read(file_.data(), file_.size(), &info_), "header");
    work_.resize(static_cast<size_t>(info_.work_words));
    handle_.resize((dymesh_decoder_size() + 7) / 8);
    check(dymesh_decoder_init(handle_.data(), 8 * handle_.size(), file_.data(), file_.size(),
                              work_.data(), work_.size(), &decoder_),
          "init");
  }
  Mesh(const Mesh &) = delete;
  Mesh &operator=(const Mesh &) = delete;
  ~Mesh() { dymesh_decoder_deinit(decoder_); }

  const dymesh_info &info() const { return info_; }

  std::vector<uint32_t> triangles() {
    std::vector<uint32_t> t(3 * static_cast<size_t>(info_.triangle_count));
    check(dymesh_decoder_triangles(decoder_, t.data(), t.size()), "triangles");
    return t;
  }

  // Frame `frame` as float x, y, z per vertex, with at most `components`
  // basis vectors per cluster (UINT32_MAX: full quality).
  std::vector<float> frame(uint32_t frame, uint32_t components = UINT32_MAX) const {
    std::vector<float> p(3 * static_cast<size_t>(info_.vertex_count));
    check(dymesh_decoder_frame_f32_lod(decoder_, frame, components, p.data(), p.size()), "frame");
    return p;
  }

 private:
  std::vector<uint8_t> file_;
  std::vector<int32_t> work_;
  std::vector<uint64_t> handle_;  // 8-byte aligned storage for the handle
  dymesh_info info_{};
  dymesh_decoder *decoder_ = nullptr;
};

}  // namespace

int main(int argc, char **argv) {
  if (argc < 2) {
    std::cerr << "usage: " << argv[0] << " FILE.dym [FRAME]\n";
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::cerr << "cannot read " << argv[1] << "\n";
    return 1;
  }
  try {
    Mesh mesh(std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                                   std::istreambuf_iterator<char>()));
    const dymesh_info &i = mesh.info();
    std::cout << "dymesh library " << dymesh_version_string() << ", format "
              << dymesh_format_version() << "\n"
              << i.vertex_count << " vertices, " << i.triangle_count << " triangles, "
              << i.frame_count << " frames, " << i.cluster_count << " clusters\n";
    const std::vector<uint32_t> t = mesh.triangles();
    for (size_t k = 0; k < 3 && 3 * k < t.size(); k++) {
      std::cout << "triangle " << k << ": " << t[3 * k] << " " << t[3 * k + 1] << " "
                << t[3 * k + 2] << "\n";
    }
    const uint32_t f = argc > 2 ? static_cast<uint32_t>(std::stoul(argv[2])) : 0;
    const std::vector<float> p = mesh.frame(f);
    const std::vector<float> coarse = mesh.frame(f, 1);
    std::cout << "frame " << f << ":\n";
    for (size_t k = 0; k < 4 && 3 * k < p.size(); k++) {
      std::printf("  vertex %zu: %.6f %.6f %.6f  (1 component: %.6f %.6f %.6f)\n", k, p[3 * k],
                  p[3 * k + 1], p[3 * k + 2], coarse[3 * k], coarse[3 * k + 1], coarse[3 * k + 2]);
    }
  } catch (const std::exception &e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
  return 0;
}
