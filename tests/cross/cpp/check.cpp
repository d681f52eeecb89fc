// C++17 conformance harness: the same check as tests/cross/c/check.c, from
// C++ through include/dymesh.h and the static library only. Usage: check
// TARGET_NAME VECTOR_DIR. Prints "TARGET: N vectors bit-exact" or the first
// difference (exit 1). Built by tests/cross/run.sh with -std=c++17 -Wall
// -Wextra -Wpedantic -Werror -fsanitize=address,undefined.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "dymesh.h"
#include "../sha256.h"

namespace {

std::string target = "cpp";

[[noreturn]] void fail(const std::string &what) {
  std::cerr << target << ": MISMATCH " << what << "\n";
  std::exit(1);
}

void check(dymesh_result r, const std::string &what) {
  if (r != DYMESH_OK) {
    std::vector<char> message(dymesh_error_message(r, nullptr, 0));
    dymesh_error_message(r, message.data(), message.size());
    fail(what + ": " + message.data());
  }
}

template <typename T>
std::string hash_values(const std::vector<T> &values) {
  static_assert(sizeof(T) == 4, "32-bit values");
  std::vector<uint32_t> bits(values.size());
  if (!values.empty()) std::memcpy(bits.data(), values.data(), 4 * values.size());
  sha256_ctx c;
  sha256_init(&c);
  sha256_update_u32le(&c, bits.data(), bits.size());
  char hex[65];
  sha256_finish_hex(&c, hex);
  return hex;
}

// One vector: its bytes, working memory and decoder handle, owned together.
struct Vector {
  std::string name;
  std::vector<uint8_t> file;
  std::vector<int32_t> work;
  std::unique_ptr<unsigned char[]> mem{new unsigned char[dymesh_decoder_size()]};
  dymesh_decoder *decoder = nullptr;
  dymesh_info info{};

  Vector(std::string n, std::vector<uint8_t> bytes) : name(std::move(n)), file(std::move(bytes)) {
    check(dymesh_info_read(file.data(), file.size(), &info), name + " info");
    work.resize(static_cast<size_t>(info.work_words));
    check(dymesh_decoder_init(mem.get(), dymesh_decoder_size(), file.data(), file.size(),
                              work.data(), work.size(), &decoder),
          name + " init");
  }
  Vector(const Vector &) = delete;
  Vector &operator=(const Vector &) = delete;
  ~Vector() { dymesh_decoder_deinit(decoder); }

  size_t values() const { return 3 * static_cast<size_t>(info.vertex_count); }
};

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3) {
    std::cerr << "usage: check TARGET_NAME VECTOR_DIR\n";
    return 2;
  }
  target = argv[1];
  // The header's macros are the library's own values, and usable in
  // constant expressions.
  static_assert(DYMESH_FORMAT_VERSION == 7, "the header is of format 7");
  constexpr uint32_t header_version =
      (DYMESH_VERSION_MAJOR << 16) | (DYMESH_VERSION_MINOR << 8) | DYMESH_VERSION_PATCH;
  if (dymesh_version() != header_version) fail("DYMESH_VERSION_* differ from the library's");
  if (dymesh_format_version() != DYMESH_FORMAT_VERSION)
    fail("DYMESH_FORMAT_VERSION differs from the library's");
  const std::string dir = argv[2];
  std::ifstream manifest(dir + "/manifest.txt");
  if (!manifest) fail("cannot open " + dir + "/manifest.txt");
  std::unique_ptr<Vector> v;
  unsigned count = 0;
  std::string line;
  while (std::getline(manifest, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string kind, expected, got;
    in >> kind;
    if (kind == "format") continue;
    if (kind == "vector") {
      std::string name, file_hash, counts[5];
      in >> name >> file_hash >> counts[0] >> counts[1] >> counts[2] >> counts[3] >> counts[4];
      if (!in) fail("bad manifest line: " + line);
      std::ifstream f(dir + "/" + name, std::ios::binary);
      std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                                 std::istreambuf_iterator<char>());
      if (!f.good() && !f.eof()) fail(name + ": cannot read");
      sha256_ctx c;
      sha256_init(&c);
      sha256_update(&c, bytes.data(), bytes.size());
      char hex[65];
      sha256_finish_hex(&c, hex);
      if (file_hash != hex) fail(name + ": the file's bytes differ from the manifest");
      v.reset();
      v = std::make_unique<Vector>(name, std::move(bytes));
      const dymesh_info &i = v->info;
      const uint32_t have[5] = {i.vertex_count, i.triangle_count, i.frame_count, i.cluster_count,
                                i.keeps_order};
      for (int k = 0; k < 5; k++) {
        if (std::to_string(have[k]) != counts[k]) fail(name + ": counts differ: " + line);
      }
      count++;
      continue;
    }
    if (!v) fail("bad manifest line: " + line);
    uint32_t a = 0, b = 0;
    if (kind == "mesh" || kind == "time" || kind == "group") {
      // Header counts, the time base, a group: compared as text.
      const dymesh_info &i = v->info;
      std::ostringstream out;
      const std::string want = line.substr(kind.size() + 1);
      if (kind == "mesh") {
        out << i.coded_vertex_count << ' ' << i.geometry_vertex_count << ' '
            << i.side_triangle_count << ' ' << i.group_count;
      } else if (kind == "time") {
        uint64_t bits = 0;
        std::memcpy(&bits, &i.start_time, sizeof bits);
        char hex[17];
        std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(bits));
        if (i.has_time) {
          out << i.frame_rate_numerator << ' ' << i.frame_rate_denominator << ' ' << hex;
        } else {
          out << "none";
        }
      } else {
        in >> a;
        dymesh_group g{};
        check(dymesh_decoder_group(v->decoder, a, &g), v->name + " " + line);
        out << a << ' ' << g.first_vertex << ' ' << (g.first_vertex + g.vertex_count) << ' '
            << g.first_triangle << ' ' << (g.first_triangle + g.triangle_count) << ' ';
        if (g.name_len == 0) out << '-';
        for (size_t k = 0; k < g.name_len; k++) {
          char h[3];
          std::snprintf(h, sizeof h, "%02x", static_cast<unsigned>(static_cast<unsigned char>(g.name[k])));
          out << h;
        }
      }
      if (out.str() != want) {
        fail(v->name + " " + kind + ": expected " + want + ", decoded " + out.str());
      }
      continue;
    }
    if (kind == "triangles") {
      in >> expected;
      std::vector<uint32_t> t(3 * static_cast<size_t>(v->info.triangle_count));
      check(dymesh_decoder_triangles(v->decoder, t.data(), t.size()), v->name + " triangles");
      got = hash_values(t);
    } else if (kind == "frame") {
      in >> a >> expected;
      std::vector<int32_t> g(v->values());
      check(dymesh_decoder_seek(v->decoder, a), v->name + " " + line);
      check(dymesh_decoder_frame(v->decoder, a, g.data(), g.size()), v->name + " " + line);
      got = hash_values(g);
    } else if (kind == "lod") {
      in >> b >> a >> expected;
      std::vector<int32_t> g(v->values());
      check(dymesh_decoder_seek(v->decoder, a), v->name + " " + line);
      check(dymesh_decoder_frame_lod(v->decoder, a, b, g.data(), g.size()), v->name + " " + line);
      got = hash_values(g);
    } else if (kind == "f32") {
      in >> a >> expected;
      std::vector<float> p(v->values());
      check(dymesh_decoder_seek(v->decoder, a), v->name + " " + line);
      check(dymesh_decoder_frame_f32(v->decoder, a, p.data(), p.size()), v->name + " " + line);
      got = hash_values(p);
    } else {
      fail("bad manifest line: " + line);
    }
    if (!in) fail("bad manifest line: " + line);
    if (got != expected) {
      fail(v->name + " " + line.substr(0, line.rfind(' ')) + ": expected " + expected +
           ", decoded " + got);
    }
  }
  v.reset();
  if (count == 0) fail("no vectors in the manifest");
  std::cout << target << ": " << count << " vectors bit-exact\n";
  return 0;
}
