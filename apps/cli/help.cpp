// The help texts (exit codes, examples) and the "did you mean" hints of the CLI (options.h).
#include <algorithm>
#include <map>
#include <vector>

#include "options.h"

namespace pbrtfilm::cli {

const char* const kExitCodes =
    "\nExit codes: 0 success (a pass, or warnings only), 1 bad input or I/O error (the message names the\n"
    "file and the byte offset or JSON path), 2 usage error (bad or contradictory options), 3 fail: the\n"
    "images differ beyond a threshold (compare, reconstruct --reference), 4 cannot judge: an image\n"
    "unreadable, of another size or without R, G, B, nothing comparable (no value finite in both), or a\n"
    "NaN/Inf in A where the reference has none.\n";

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


// The nearest of `names` to `w`: one it starts, else the smallest edit
// distance (at most half the word); empty when none is that near.
std::string NearestWord(const std::string& w, const std::vector<std::string>& names) {
  std::string best;
  size_t bestD = std::string::npos;
  for (const std::string& n : names) {
    if (!w.empty() && n.compare(0, w.size(), w) == 0) return n;
    std::vector<size_t> d(n.size() + 1);
    for (size_t j = 0; j <= n.size(); ++j) d[j] = j;
    for (size_t i = 1; i <= w.size(); ++i) {
      size_t prev = d[0];
      d[0] = i;
      for (size_t j = 1; j <= n.size(); ++j) {
        const size_t cur = d[j];
        d[j] = std::min({d[j] + 1, d[j - 1] + 1, prev + (w[i - 1] == n[j - 1] ? 0 : 1)});
        prev = cur;
      }
    }
    if (d[n.size()] < bestD) {
      bestD = d[n.size()];
      best = n;
    }
  }
  return bestD <= std::max<size_t>(1, w.size() / 2) ? best : std::string();
}

// "; did you mean \"reconstruct\"?" for the nearest name (NearestWord), or "".
std::string NearestName(const std::string& w, const std::vector<std::string>& names) {
  const std::string n = NearestWord(w, names);
  return n.empty() ? n : "; did you mean \"" + n + "\"?";
}

// "; did you mean \"--threads\"?" for the unknown options CLI11 left over
// (its ExtrasError), the nearest among the subcommand's own option names.
std::string UnknownOptionHint(const CLI::App& app, const CLI::App& sub) {
  std::vector<std::string> names;  // without their dashes: "--frobnicate" is not near "--format"
  for (const CLI::Option* o : sub.get_options())
    for (const std::string& l : o->get_lnames()) names.push_back(l);
  std::vector<std::string> left = sub.remaining();
  for (const std::string& r : app.remaining()) left.push_back(r);
  for (const std::string& w : left) {
    const size_t b = w.find_first_not_of('-');
    if (w.empty() || w[0] != '-' || b == std::string::npos) continue;
    const std::string word = w.substr(b);
    const std::string n = NearestWord(word.substr(0, word.find('=')), names);  // --optoin=VALUE
    if (!n.empty()) return "; did you mean \"--" + n + "\"?";
  }
  return "";
}

// Each subcommand's --help ends with its examples (ExamplesFooter), before the exit codes.
void AddExampleFooters(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    std::string f = sub->get_footer();
    const size_t at = f.rfind(kExitCodes);
    f.insert(at == std::string::npos ? f.size() : at, ExamplesFooter(sub->get_name()));
    sub->footer(f);
  }
}

const char* const kHelpUsage =
    "Usage: pbrtfilm help [SUBCOMMAND | --man | --bash-completion]\n\n"
    "Prints the subcommands (no argument), a subcommand's options and examples (as pbrtfilm SUBCOMMAND --help),\n"
    "the man page (--man, roff) or the bash completion script (--bash-completion), both generated from the\n"
    "options' own definitions.\n";

}  // namespace pbrtfilm::cli
