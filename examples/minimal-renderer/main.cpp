// A minimal renderer: an analytic scene (a soft-edged disc on a gradient, with
// a thin bright ring) rendered by several std::thread workers, 16 x 16 tiles
// in the order pbrt-v3's SamplerIntegrator hands them out, each tile's camera
// samples recorded through one pbrtfilm buffer and flushed when the tile is
// done (one block per tile, in the order the tiles finish, as pbrt-v3's
// MergeFilmTile order), plus a few splats (a light tracer's contributions).
//
//   minimal-renderer OUT.bin [--spp N] [--threads N] [--film OUT.pfm]
//
// --film also reconstructs the dump in process (pbrtfilm::ReconstructDump,
// box filter) and writes the image as PFM.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <pbrtfilm/pbrtfilm.h>

namespace {

constexpr int kWidth = 160, kHeight = 120, kTile = 16;

// Radiance at film position (x, y), in pixels.
void Scene(float x, float y, float L[3]) {
  const float cx = 80, cy = 60, r = std::hypot(x - cx, y - cy);
  const float disc = 1.f / (1.f + std::exp((r - 35.f) * 2.f));
  const float ring = std::abs(r - 45.f) < 0.75f ? 4.f : 0.f;
  L[0] = 0.1f + 0.6f * disc + ring;
  L[1] = 0.1f + 0.3f * x / kWidth + 0.2f * disc;
  L[2] = 0.2f + 0.5f * y / kHeight + ring * 0.5f;
}

bool WritePfm(const std::string& path, const pbrtfilm::FilmImage& img) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  bool ok = std::fprintf(f, "PF\n%d %d\n-1.000000\n", img.width, img.height) > 0;
  for (int y = img.height - 1; y >= 0 && ok; --y)
    ok = std::fwrite(&img.rgb[size_t(y) * img.width * 3], 12, size_t(img.width), f) == size_t(img.width);
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: minimal-renderer OUT.bin [--spp N] [--threads N] [--film OUT.pfm]\n");
    return 2;
  }
  const std::string out = argv[1];
  int spp = 4, threads = 4;
  std::string film;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--spp") spp = std::atoi(argv[i + 1]);
    else if (a == "--threads") threads = std::atoi(argv[i + 1]);
    else if (a == "--film") film = argv[i + 1];
    else {
      std::fprintf(stderr, "minimal-renderer: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (spp < 1 || threads < 1) {
    std::fprintf(stderr, "minimal-renderer: --spp and --threads must be positive\n");
    return 2;
  }
  try {
    pbrtfilm::DumpOptions opts;
    opts.width = kWidth;
    opts.height = kHeight;
    pbrtfilm::DumpWriter writer(out, opts);
    const int tilesX = (kWidth + kTile - 1) / kTile, tilesY = (kHeight + kTile - 1) / kTile;
    std::atomic<int> next{0};
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t)
      workers.emplace_back([&, t] {
        std::mt19937 rng(1234u + unsigned(t));
        std::uniform_real_distribution<float> u(0.f, 1.f);
        pbrtfilm::DumpWriter::Buffer tileBuffer = writer.NewBuffer(size_t(kTile) * kTile * spp + 64);
        pbrtfilm::DumpWriter::Buffer splats = writer.NewBuffer(4096);
        for (int tile; (tile = next++) < tilesX * tilesY;) {
          const int x0 = (tile % tilesX) * kTile, y0 = (tile / tilesX) * kTile;
          for (int y = y0; y < std::min(y0 + kTile, kHeight); ++y)
            for (int x = x0; x < std::min(x0 + kTile, kWidth); ++x)
              for (int s = 0; s < spp; ++s) {
                const float px = float(x) + u(rng), py = float(y) + u(rng);
                float L[3];
                Scene(px, py, L);
                tileBuffer.AddSample(px, py, L[0], L[1], L[2], 1.f);
              }
          tileBuffer.Flush();  // the tile's block, appended as the tile is merged
          splats.AddSplat(float(x0) + u(rng) * kTile, float(y0) + u(rng) * kTile, 0.5f, 0.5f, 0.5f);
        }
      });
    for (auto& w : workers) w.join();
    writer.Close();  // throws if any byte could not be written
    std::printf("minimal-renderer: %llu camera samples, %llu splats -> %s\n",
                (unsigned long long)writer.Samples(), (unsigned long long)writer.Splats(), out.c_str());
    if (!film.empty()) {
      pbrtfilm::ReconstructSettings s;  // pbrt-v3's default: box, radius 0.5
      const pbrtfilm::FilmImage img = pbrtfilm::ReconstructDump({out}, s);
      if (!WritePfm(film, img)) {
        std::fprintf(stderr, "minimal-renderer: cannot write %s\n", film.c_str());
        return 1;
      }
    }
  } catch (const pbrtfilm::Error& e) {
    std::fprintf(stderr, "minimal-renderer: %s\n", e.what());
    return 1;
  }
  return 0;
}
