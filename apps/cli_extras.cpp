#include "cli_extras.h"

#include <map>
#include <vector>

namespace pbrtfilm {

void AddDisplayOptions(CLI::App* s, DisplayArgs& a) {
  s->add_option("--exposure", a.exposure,
                "Multiply the developed image by 2^STOPS before it is encoded (any format; recorded as "
                "pbrtfilm:exposure)");
  s->add_option("--tonemap", a.tonemap,
                "Tone curve before the sRGB encoding of 8-bit output (PNG): clamp (default: values above 1 clip), "
                "reinhard (x / (1 + x)) or aces (a filmic curve); recorded as pbrtfilm:tonemap")
      ->check(CLI::IsMember({"clamp", "reinhard", "aces"}));
}

DisplayTransform FinishDisplayOptions(const DisplayArgs& a, const CLI::App& sub) {
  DisplayTransform d;
  d.exposure = a.exposure;
  d.tonemap = ParseTonemap(a.tonemap);
  d.exposureGiven = sub.count("--exposure") > 0;
  d.tonemapGiven = sub.count("--tonemap") > 0;
  return d;
}

std::string ExamplesFooter(const std::string& subcommand) {
  static const std::map<std::string, std::vector<const char*>> kExamples = {
      {"reconstruct",
       {"pbrtfilm reconstruct data/example.bin -o example.exr --filter gaussian",
        "pbrtfilm reconstruct data/example.bin -o example.png --filter mitchell --exposure 1 --tonemap reinhard",
        "pbrtfilm reconstruct data/example.bin -o never-written.exr --filter sinc --dry-run"}},
      {"compare",
       {"pbrtfilm synth zoneplate -o zp.bin --spp 16 --reference zp-ref.exr --filter gaussian -q",
        "pbrtfilm reconstruct zp.bin -o zp.exr --filter gaussian -q",
        "pbrtfilm compare zp.exr zp-ref.exr --fail-threshold 0.5 --fail-percent 1 --diff-image diff.exr"}},
      {"info",
       {"pbrtfilm info data/example.bin --radius 2",
        "pbrtfilm reconstruct data/example.bin -o example.exr -q",
        "pbrtfilm info example.exr --json"}},
      {"merge",
       {"pbrtfilm split data/example.bin -n 2 -o shard",
        "for i in 0 1; do pbrtfilm reconstruct shard-$i.bin -o part-$i.exr --partial -q; done",
        "pbrtfilm merge part-0.exr part-1.exr -o merged.exr --aov count"}},
      {"split",
       {"pbrtfilm split data/example.bin -n 4 -o shard",
        "cat data/example.bin | pbrtfilm split - -n 2 -o piped --chunk-records 1024"}},
      {"synth",
       {"pbrtfilm synth zoneplate -o zoneplate.bin --spp 64 --reference zoneplate-ref.exr --filter gaussian",
        "pbrtfilm synth edge -o edge.bin --resolution 64 32 --order random"}},
      {"bench",
       {"pbrtfilm bench data/example.bin --pbrt-scene data/example.pbrt --filter box,gaussian,mitchell --spp 1,2,all "
        "--repeat 1 --plot bench.png",
        "pbrtfilm synth zoneplate -o zp.bin --spp 16 --reference zp-ref.exr --filter gaussian -q",
        "pbrtfilm bench zp.bin --reference zp-ref.exr --filter gaussian --filter-table 16,exact --spp 4,16 --json "
        "bench.json --csv bench.csv -q"}},
      {"explain",
       {"pbrtfilm explain data/example.bin --pixel 100 70 --top 5",
        "pbrtfilm explain data/example.bin --filter gaussian --top-pixels 3 --top 2 --json"}},
      {"develop",
       {"pbrtfilm reconstruct data/example.bin -o part.exr --filter gaussian --partial -q",
        "pbrtfilm develop part.exr -o developed.png --exposure -0.5 --tonemap aces",
        "pbrtfilm develop part.exr -o developed.exr --aov weight,count"}},
  };
  const auto it = kExamples.find(subcommand);
  if (it == kExamples.end()) return "";
  std::string f = "\nExamples:\n";
  for (const char* line : it->second) f += std::string("  ") + line + "\n";
  return f;
}

}  // namespace pbrtfilm
