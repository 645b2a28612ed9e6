// Which layout and zstd level for the compressed record block (kind 3):
// compresses a binary dump's blocks (as they are, up to GROUP records of one
// kind each) four ways at several levels and prints the size ratio and the
// compression and decompression speeds. The numbers behind kind 3's layout
// (byte planes) and default level (3), bench/COMPRESSION.md.
//   g++ -O2 -o compress_layouts bench/compress_layouts.cpp -lzstd
//   ./compress_layouts DUMP.bin [GROUP]
// Layouts: 0 the records as they are (interleaved), 1 byte planes (kind 3's),
// 2 byte planes of each field's difference to the previous record's (as
// u32), 3 byte planes of each field XORed with the previous record's.
#include <zstd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: compress_layouts DUMP.bin [GROUP]\n");
    return 2;
  }
  std::FILE* f = std::fopen(argv[1], "rb");
  if (!f) return 1;
  std::vector<unsigned char> d;
  unsigned char buf[1 << 16];
  for (size_t k; (k = std::fread(buf, 1, sizeof buf, f)) > 0;) d.insert(d.end(), buf, buf + k);
  std::fclose(f);
  if (d.size() < 48) return 1;
  const size_t group = argc > 2 ? size_t(std::atol(argv[2])) : (1u << 20);
  uint32_t headerBytes;
  std::memcpy(&headerBytes, &d[12], 4);
  // the dump's record blocks, cut at GROUP records
  std::vector<std::vector<unsigned char>> groups;
  for (size_t off = headerBytes; off + 8 <= d.size();) {
    uint32_t kind, n;
    std::memcpy(&kind, &d[off], 4);
    std::memcpy(&n, &d[off + 4], 4);
    off += 8;
    if (kind > 2) {  // an extension block
      off += n;
      continue;
    }
    for (size_t i = 0; i < n; i += group) {
      const size_t k = std::min<size_t>(group, n - i);
      if (off + 24 * (i + k) > d.size()) return 1;
      groups.emplace_back(d.begin() + long(off + 24 * i), d.begin() + long(off + 24 * (i + k)));
    }
    off += 24 * size_t(n);
  }
  size_t raw = 0;
  for (auto& g : groups) raw += g.size();
  std::printf("%s: %zu blocks (of at most %zu records), %zu record bytes\n", argv[1], groups.size(), group, raw);
  std::printf("| layout | level | ratio | compress MB/s | decompress MB/s |\n|---|---:|---:|---:|---:|\n");
  const char* names[] = {"interleaved", "byte planes", "delta + planes", "xor + planes"};
  for (int layout = 0; layout < 4; ++layout)
    for (int level : {1, 3, 6, 9, 19}) {
      size_t total = 0;
      double ct = 0, dt = 0;
      for (auto& g : groups) {
        const size_t n = g.size() / 24;
        std::vector<unsigned char> t(g.size());
        const auto t0 = Clock::now();
        if (layout == 0) {
          t = g;
        } else {
          std::vector<uint32_t> w(n * 6);
          std::memcpy(w.data(), g.data(), g.size());
          if (layout == 2)
            for (size_t i = n; i-- > 1;)
              for (int j = 0; j < 6; ++j) w[i * 6 + j] -= w[(i - 1) * 6 + j];
          if (layout == 3)
            for (size_t i = n; i-- > 1;)
              for (int j = 0; j < 6; ++j) w[i * 6 + j] ^= w[(i - 1) * 6 + j];
          const auto* b = reinterpret_cast<const unsigned char*>(w.data());
          for (size_t i = 0; i < n; ++i)
            for (int j = 0; j < 24; ++j) t[size_t(j) * n + i] = b[i * 24 + size_t(j)];
        }
        std::vector<unsigned char> c(ZSTD_compressBound(t.size()));
        const size_t cs = ZSTD_compress(c.data(), c.size(), t.data(), t.size(), level);
        if (ZSTD_isError(cs)) return 1;
        total += cs + 24;  // + block header and kind 3's sub-header
        const auto t1 = Clock::now();
        std::vector<unsigned char> back(t.size());
        if (ZSTD_isError(ZSTD_decompress(back.data(), back.size(), c.data(), cs))) return 1;
        const auto t2 = Clock::now();
        ct += std::chrono::duration<double>(t1 - t0).count();
        dt += std::chrono::duration<double>(t2 - t1).count();
      }
      std::printf("| %s | %d | %.2f | %.0f | %.0f |\n", names[layout], level, double(raw) / double(total),
                  double(raw) / ct / 1e6, double(raw) / dt / 1e6);
    }
  return 0;
}
