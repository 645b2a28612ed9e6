#include "docgen.h"

#include <algorithm>
#include <map>
#include <sstream>
#include <vector>

#include "filter/filters.h"
#include "pbrtfilm/version.h"

namespace {

// roff: backslashes and hyphens escaped, no line starting with a control character.
std::string Roff(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '\\') o += "\\e";
    else if (c == '-') o += "\\-";
    else o += c;
  }
  std::string r;
  std::istringstream lines(o);
  std::string line;
  bool first = true;
  while (std::getline(lines, line)) {
    if (!first) r += "\n";
    first = false;
    if (!line.empty() && (line[0] == '.' || line[0] == '\'')) r += "\\&";
    r += line;
  }
  return r;
}

std::vector<CLI::App*> Subcommands(CLI::App& app) {
  return app.get_subcommands([](CLI::App*) { return true; });
}

std::string OptionNames(const CLI::Option* o) {
  std::string n;
  for (const std::string& s : o->get_snames()) n += (n.empty() ? "-" : ", -") + s;
  for (const std::string& l : o->get_lnames()) n += (n.empty() ? "--" : ", --") + l;
  return n;
}

std::string OptionValue(const CLI::Option* o) {
  if (o->get_items_expected_max() == 0) return "";  // a flag
  std::string t = o->get_type_name();
  const int n = o->get_items_expected_max();
  if (t.empty()) t = "VALUE";
  return n > 1 && n < 100 ? " " + t + " x " + std::to_string(n) : " " + t;
}

// Value completions for options whose values are names that no validator
// lists (CompletionWords adds the validators' sets).
const std::map<std::string, std::string>& ValueWords() {
  static const std::map<std::string, std::string> m = {
      {"--format", "exr pfm png tif hdr"},
      {"--filter-table", "16 exact"},
      {"--exr-compression", "none zip rle zips piz pxr24 b44 b44a dwaa dwab"},
  };
  return m;
}

// The values each option's own validator accepts (CLI11 writes an IsMember
// set into the option's type name as "TEXT:{a,b,c}"), over every
// subcommand, then the words above for options that take lists or names
// without a set (--filter, --format): every value the CLI accepts.
std::map<std::string, std::vector<std::string>> CompletionWords(CLI::App& app) {
  std::map<std::string, std::vector<std::string>> words;
  auto add = [&](const std::string& opt, const std::string& w) {
    std::vector<std::string>& v = words[opt];
    if (!w.empty() && std::find(v.begin(), v.end(), w) == v.end()) v.push_back(w);
  };
  for (CLI::App* s : Subcommands(app))
    for (const CLI::Option* o : s->get_options([](const CLI::Option*) { return true; })) {
      if (o->get_positional()) continue;
      const std::string t = o->get_type_name();
      const size_t b = t.find(":{"), e = t.find('}', b);
      if (b == std::string::npos || e == std::string::npos) continue;
      std::stringstream set(t.substr(b + 2, e - b - 2));
      for (std::string w; std::getline(set, w, ',');)
        for (const std::string& l : o->get_lnames()) add("--" + l, w);
    }
  for (const pbrtfilm::FilterSpec& f : pbrtfilm::AllFilters()) {  // the filter list: the filter specs
    add("--filter", f.name);
    if (f.alias) add("--filter", f.alias);
  }
  for (const auto& kv : ValueWords()) {
    std::stringstream list(kv.second);
    for (std::string w; list >> w;) add(kv.first, w);
  }
  return words;
}

}  // namespace

std::string ManPage(CLI::App& app, const std::string& exitCodes) {
  std::ostringstream m;
  m << ".TH PBRTFILM 1 \"\" \"pbrtfilm " << PBRTFILM_VERSION << "\" \"User Commands\"\n";
  m << ".SH NAME\npbrtfilm \\- reconstruct images from renderer sample dumps, as pbrt\\-v3's film\n";
  m << ".SH SYNOPSIS\n";
  for (CLI::App* s : Subcommands(app)) m << ".B pbrtfilm " << s->get_name() << "\n.RI [ options ]\n.br\n";
  m << ".B pbrtfilm help\n.RI [ subcommand ]\n.br\n.B pbrtfilm \\-\\-version\n";
  m << ".SH DESCRIPTION\n" << Roff(app.get_description()) << ".\n";
  m << ".PP\nA renderer records every camera sample its film receives (pFilm, L, weight) and every splat; "
       "pbrtfilm streams such a dump through a reconstruction filter into an image (EXR, PNG, PFM, TIFF, HDR) "
       "with pbrt\\-v3's film arithmetic, the same bits for any thread count.\n";
  for (CLI::App* s : Subcommands(app)) {
    m << ".SH \"PBRTFILM " << Roff(s->get_name()) << "\"\n" << Roff(s->get_description()) << ".\n";
    std::vector<const CLI::Option*> pos, opts;
    for (const CLI::Option* o : s->get_options([](const CLI::Option*) { return true; }))
      (o->get_positional() ? pos : opts).push_back(o);
    if (!pos.empty()) {
      m << ".PP\nArguments:\n";
      for (const CLI::Option* o : pos)
        m << ".TP\n.I " << Roff(o->get_name()) << (o->get_required() ? "" : " (optional)") << "\n"
          << Roff(o->get_description()) << "\n";
    }
    m << ".PP\nOptions:\n";
    for (const CLI::Option* o : opts)
      m << ".TP\n.B " << Roff(OptionNames(o)) << "\\fI" << Roff(OptionValue(o)) << "\\fR\n"
        << Roff(o->get_description().empty() ? std::string("(no description)") : o->get_description()) << "\n";
  }
  m << ".SH EXIT STATUS\n" << Roff(exitCodes.substr(exitCodes.find_first_not_of('\n'))) << "\n";
  m << ".SH EXAMPLES\n"
       ".nf\n"
       "pbrtfilm reconstruct frame.bin \\-o frame.exr \\-\\-filter gaussian\n"
       "pbrtfilm reconstruct frame.bin \\-\\-pbrt\\-scene scene.pbrt \\-o frame.exr\n"
       "zstdcat frame.bin.zst | pbrtfilm reconstruct \\- \\-o \\- \\-\\-format pfm > frame.pfm\n"
       "pbrtfilm info frame.bin \\-\\-json\n"
       "pbrtfilm compare new.exr ref.exr \\-\\-fail\\-threshold 0.01 \\-\\-fail\\-percent 1\n"
       "pbrtfilm split frame.bin \\-n 4 \\-o shard\n"
       "pbrtfilm reconstruct shard\\-0.bin \\-o part0.exr \\-\\-partial\n"
       "pbrtfilm merge part0.exr part1.exr part2.exr part3.exr \\-o frame.exr\n"
       ".fi\n";
  m << ".SH ENVIRONMENT\n"
       ".TP\n.B SOURCE_DATE_EPOCH\nfixes the DateTime of TIFF output (reproducible bytes).\n"
       ".TP\n.B PBRTFILM_KERNEL, PBRTFILM_LISTING, PBRTFILM_FAST_PATHS\npin choices that are otherwise automatic "
       "(for benchmarks and tests; the pixels are the same either way).\n"
       ".TP\n.B PBRTFILM_OIIO_MODULE\nthe OpenImageIO output module to load (default: the installed one).\n";
  m << ".SH SEE ALSO\n.BR oiiotool (1),\n.BR idiff (1),\n.BR iinfo (1)\n";
  return m.str();
}

std::string BashCompletion(CLI::App& app) {
  std::ostringstream b;
  std::string subs;
  for (CLI::App* s : Subcommands(app)) subs += (subs.empty() ? "" : " ") + s->get_name();
  b << "# bash completion for pbrtfilm " << PBRTFILM_VERSION << " (generated by: pbrtfilm help --bash-completion)\n";
  b << "_pbrtfilm() {\n"
       "  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]} sub= w i\n"
       "  for ((i = 1; i < COMP_CWORD; i++)); do\n"
       "    w=${COMP_WORDS[i]}\n"
       "    case $w in " << [&] {
         std::string alts;
         for (CLI::App* s : Subcommands(app)) alts += (alts.empty() ? "" : "|") + s->get_name();
         return alts + "|help";
       }() << ") sub=$w; break;; esac\n"
       "  done\n"
       "  if [ -z \"$sub\" ]; then\n"
       "    COMPREPLY=($(compgen -W \"" << subs << " help --help --version\" -- \"$cur\")); return\n"
       "  fi\n"
       "  if [ \"$sub\" = help ]; then COMPREPLY=($(compgen -W \"" << subs << "\" -- \"$cur\")); return; fi\n"
       "  case $prev in\n";
  const auto words = CompletionWords(app);
  for (const auto& kv : words) {
    std::string list;
    for (const std::string& w : kv.second) list += (list.empty() ? "" : " ") + w;
    b << "    " << kv.first << ") COMPREPLY=($(compgen -W \"" << list << "\" -- \"$cur\")); return;;\n";
  }
  // Options whose value is a path complete file names; other values (numbers) nothing.
  std::string fileOpts, numOpts;
  for (CLI::App* s : Subcommands(app))
    for (const CLI::Option* o : s->get_options([](const CLI::Option*) { return true; })) {
      if (o->get_positional() || o->get_items_expected_max() == 0) continue;
      for (const std::string& l : o->get_lnames()) {
        const std::string n = "--" + l;
        if (words.count(n)) continue;
        const bool file = n == "--output" || n == "--stats-json" || n == "--pbrt-scene" || n == "--diff-image" ||
                          n == "--reference";
        std::string& list = file ? fileOpts : numOpts;
        if (("|" + list + "|").find("|" + n + "|") == std::string::npos) list += (list.empty() ? "" : "|") + n;
      }
    }
  b << "    -o|" << fileOpts << ") COMPREPLY=($(compgen -f -- \"$cur\")); return;;\n";
  if (!numOpts.empty()) b << "    " << numOpts << ") COMPREPLY=(); return;;\n";
  b << "  esac\n  local opts\n  case $sub in\n";
  for (CLI::App* s : Subcommands(app)) {
    std::string opts;
    for (const CLI::Option* o : s->get_options([](const CLI::Option*) { return true; })) {
      if (o->get_positional()) continue;
      for (const std::string& sn : o->get_snames()) opts += " -" + sn;
      for (const std::string& l : o->get_lnames()) opts += " --" + l;
    }
    b << "    " << s->get_name() << ") opts=\"" << opts.substr(opts.empty() ? 0 : 1) << "\";;\n";
  }
  b << "  esac\n"
       "  if [[ $cur == -* ]]; then COMPREPLY=($(compgen -W \"$opts\" -- \"$cur\"))\n"
       "  elif [ \"$sub\" = synth ] && [ \"$prev\" = synth ]; then COMPREPLY=($(compgen -W \"constant zoneplate edge hdrdisc\" -- \"$cur\"))\n"
       "  else COMPREPLY=($(compgen -f -- \"$cur\")); fi\n"
       "}\n"
       "complete -o filenames -o bashdefault -F _pbrtfilm pbrtfilm\n";
  return b.str();
}
