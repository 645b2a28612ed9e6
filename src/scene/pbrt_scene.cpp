#include "scene/pbrt_scene.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <climits>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "base/errors.h"

namespace pbrtfilm {

namespace {

struct Token {
  std::string text;  // without the quotes, escapes decoded
  bool quoted = false;
  int line = 0;
  std::string file;  // for messages: a statement may run to the end of an included file
};

// One file's characters, tokenised as pbrt-v3's Tokenizer::Next does.
class Tokenizer {
 public:
  // `cut`: the text is the first kMaxSceneFileBytes of a longer file (up to
  // its last line break): its end is not the file's end.
  Tokenizer(std::string text, std::string name, bool cut = false)
      : text_(std::move(text)), name_(std::move(name)), cut_(cut) {}
  const std::string& Name() const { return name_; }
  int Line() const { return line_; }

  [[noreturn]] void Fail(const Token& t, const std::string& msg) const {
    throw InputError(name_ + ":" + std::to_string(t.line) + ": " + msg);
  }

  // false at the end of the file.
  bool Next(Token& t) {
    if (!NextInText(t)) {
      if (cut_)
        throw InputError(name_ + ":" + std::to_string(line_) + ": no WorldBegin in the first " +
                         std::to_string(kMaxSceneFileBytes >> 20) + " MiB of the file (pbrtfilm reads a scene's "
                         "statements up to WorldBegin, at most that much of each file)");
      return false;
    }
    return true;
  }

 private:
  bool NextInText(Token& t) {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r') {
        ++pos_;
      } else if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '\r') ++pos_;
      } else if (c == '"') {
        t = Token{};
        t.quoted = true;
        t.line = line_;
        t.file = name_;
        ++pos_;
        while (true) {
          if (pos_ >= text_.size()) Fail(t, "premature end of file inside a quoted string");
          const char d = text_[pos_++];
          if (d == '"') break;
          if (d == '\n') Fail(t, "unterminated string");
          if (d == '\\') {
            if (pos_ >= text_.size()) Fail(t, "premature end of file after '\\'");
            const char e = text_[pos_++];
            switch (e) {
              case 'b': t.text += '\b'; break;
              case 'f': t.text += '\f'; break;
              case 'n': t.text += '\n'; break;
              case 'r': t.text += '\r'; break;
              case 't': t.text += '\t'; break;
              case '\\': case '\'': case '"': t.text += e; break;
              default: Fail(t, std::string("unexpected escaped character '") + e + "'");
            }
          } else {
            t.text += d;
          }
        }
        return true;
      } else if (c == '[' || c == ']') {
        t = Token{std::string(1, c), false, line_, name_};
        ++pos_;
        return true;
      } else {
        t = Token{};
        t.line = line_;
        t.file = name_;
        while (pos_ < text_.size()) {
          const char d = text_[pos_];
          if (d == ' ' || d == '\n' || d == '\t' || d == '\r' || d == '"' || d == '[' || d == ']') break;
          t.text += d;
          ++pos_;
        }
        return true;
      }
    }
    return false;
  }

  std::string text_, name_;
  bool cut_ = false;
  size_t pos_ = 0;
  int line_ = 1;
};

struct Param {
  std::string type, name;
  std::vector<double> numbers;
  std::vector<std::string> strings;
  int line = 0;
  bool used = false;
};

const std::set<std::string> kParamTypes = {"float",  "integer", "bool",   "point2",  "vector2", "point3",
                                           "vector3", "point",  "vector", "normal",  "normal3", "string",
                                           "texture", "color",  "rgb",    "xyz",     "blackbody", "spectrum"};

// Scene text as messages quote it (errors.h).
std::string Shorten(const std::string& s) { return QuotedText(s, 60); }

// A number as pbrt's tokenizer reads one: decimal digits with an optional
// sign, point and exponent. Not hex (0x10), inf or nan, which strtod takes.
bool ParseDouble(const std::string& s, double& v) {
  size_t i = 0, digits = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    size_t e = 0;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++e;
    if (e == 0) return false;
  }
  if (i != s.size()) return false;
  v = std::strtod(s.c_str(), nullptr);
  return true;
}

std::string Folder(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string RealPath(const std::string& path) {
  char* real = ::realpath(path.c_str(), nullptr);
  std::string r = real ? real : path;
  std::free(real);
  return r;
}

// A scene file's text: a regular file only (a FIFO or a device such as
// /dev/zero could be read forever), at most kMaxSceneFileBytes of it (cut at
// its last line break before that; `cut` says so).
std::string ReadSceneFile(const std::string& path, const std::string& where, bool* cut) {
  *cut = false;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError(where + "cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const bool dir = S_ISDIR(st.st_mode);
    ::close(fd);
    throw InputError(where + (dir ? "is a directory" : "is not a regular file (a scene is read from a file, not a "
                                                      "FIFO or a device)"));
  }
  std::string text;
  size_t got = 0;
  while (got <= kMaxSceneFileBytes) {  // until the end, or one byte past the cap
    if (got == text.size()) text.resize(std::min<size_t>(std::max<size_t>(2 * got, size_t(st.st_size) + 1) + 4096,
                                                         kMaxSceneFileBytes + 1));
    const ssize_t r = ::read(fd, &text[got], text.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int e = errno;
      ::close(fd);
      throw InputError(where + "read failed: " + std::strerror(e));
    }
    if (r == 0) break;
    got += size_t(r);
  }
  ::close(fd);
  text.resize(got);
  if (got > kMaxSceneFileBytes) {
    *cut = true;
    const size_t nl = text.rfind('\n', kMaxSceneFileBytes);
    text.resize(nl == std::string::npos ? 0 : nl + 1);
  }
  return text;
}

class SceneParser {
 public:
  SceneParser(PbrtScene& scene, std::string mainFolder) : s_(scene), folder_(std::move(mainFolder)) {}

  void Run(std::string text, const std::string& name, bool cut = false) {
    totalBytes_ = text.size();
    files_.push_back(std::make_unique<Tokenizer>(std::move(text), name, cut));
    keys_.push_back(RealPath(name));
    Token t;
    while (NextToken(t)) {
      if (t.quoted || t.text == "[" || t.text == "]")
        Fail(t, "unexpected " + Quote(t) + " where a statement was expected");
      if (t.text == "WorldBegin") break;  // the world block is not read
      Statement(t);
    }
    Finish();
  }

 private:
  PbrtScene& s_;
  std::string folder_;
  std::vector<std::unique_ptr<Tokenizer>> files_;
  std::vector<std::string> keys_;  // each open file's real path, to refuse an Include cycle
  uint64_t totalBytes_ = 0;        // of every file read, against kMaxSceneBytes
  bool haveUnget_ = false;
  Token unget_;
  std::string ungetFile_;
  // The statements that decide the settings, each with its file:line.
  struct Stmt {
    std::string kind, name, where;
    std::vector<Param> params;
  };
  std::optional<Stmt> film_, filter_, sampler_, integrator_;

  static std::string Quote(const Token& t) { return t.quoted ? "\"" + Shorten(t.text) + "\"" : "'" + Shorten(t.text) + "'"; }

  [[noreturn]] static void Fail(const Token& t, const std::string& msg) {
    throw InputError(t.file + ":" + std::to_string(t.line) + ": " + msg);
  }
  static std::string Where(const Token& t) { return t.file + ":" + std::to_string(t.line); }

  bool NextToken(Token& t) {
    if (haveUnget_) {
      haveUnget_ = false;
      t = unget_;
      return true;
    }
    while (!files_.empty()) {
      if (files_.back()->Next(t)) return true;
      if (files_.size() == 1) return false;  // keep the main file for messages
      files_.pop_back();
      keys_.pop_back();
    }
    return false;
  }
  void Unget(const Token& t) {
    unget_ = t;
    haveUnget_ = true;
  }
  Token Required(const Token& stmt, const char* what) {
    Token t;
    if (!NextToken(t)) Fail(stmt, stmt.text + ": premature end of file, expected " + what);
    return t;
  }
  std::string String(const Token& stmt) {
    Token t = Required(stmt, "a quoted string");
    if (!t.quoted) Fail(t, stmt.text + ": expected a quoted string, found " + Quote(t));
    return t.text;
  }
  double Number(const Token& stmt) {
    Token t = Required(stmt, "a number");
    double v;
    if (t.quoted || !ParseDouble(t.text, v)) Fail(t, stmt.text + ": expected a number, found " + Quote(t));
    return v;
  }
  void Numbers(const Token& stmt, int n) {
    for (int i = 0; i < n; ++i) Number(stmt);
  }
  void Bracketed(const Token& stmt, int n) {
    Token t = Required(stmt, "'['");
    if (t.quoted || t.text != "[") Fail(t, stmt.text + ": expected '[', found " + Quote(t));
    Numbers(stmt, n);
    t = Required(stmt, "']'");
    if (t.quoted || t.text != "]") Fail(t, stmt.text + ": expected ']' after " + std::to_string(n) + " numbers, found " + Quote(t));
  }

  // "type name" value-or-list pairs, as pbrt-v3's parseParams.
  std::vector<Param> Params(const Token& stmt) {
    std::vector<Param> ps;
    Token decl;
    while (NextToken(decl)) {
      if (!decl.quoted) {
        Unget(decl);
        break;
      }
      Param p;
      p.line = decl.line;
      std::istringstream words(decl.text);
      std::string extra;
      words >> p.type >> p.name >> extra;
      if (p.type.empty()) Fail(decl, stmt.text + ": parameter \"" + Shorten(decl.text) + "\" has no type");
      if (!kParamTypes.count(p.type))
        Fail(decl, stmt.text + ": parameter \"" + Shorten(decl.text) + "\": unknown type \"" + Shorten(p.type) + "\"");
      if (p.name.empty()) Fail(decl, stmt.text + ": parameter \"" + Shorten(decl.text) + "\" has no name");
      auto add = [&](const Token& v) {
        if (v.quoted || v.text == "true" || v.text == "false") {  // pbrt-v4 writes bools bare
          if (!p.numbers.empty()) Fail(v, stmt.text + ": \"" + Shorten(decl.text) + "\": mixed string and numeric values");
          p.strings.push_back(v.text);
        } else {
          double x;
          if (!ParseDouble(v.text, x))
            Fail(v, stmt.text + ": \"" + Shorten(decl.text) + "\": expected a number or a quoted string, found " + Quote(v));
          if (!p.strings.empty()) Fail(v, stmt.text + ": \"" + Shorten(decl.text) + "\": mixed string and numeric values");
          p.numbers.push_back(x);
        }
      };
      Token v = Required(stmt, "a parameter value");
      if (!v.quoted && v.text == "[") {
        while (true) {
          Token w;
          if (!NextToken(w)) Fail(v, stmt.text + ": \"" + Shorten(decl.text) + "\": premature end of file, expected ']'");
          if (!w.quoted && w.text == "]") break;
          if (!w.quoted && w.text == "[") Fail(w, stmt.text + ": \"" + Shorten(decl.text) + "\": unexpected '['");
          add(w);
        }
      } else if (!v.quoted && v.text == "]") {
        Fail(v, stmt.text + ": \"" + Shorten(decl.text) + "\": unexpected ']'");
      } else {
        add(v);
      }
      // A parameter given twice with the same type: the last one counts
      // (pbrt-v3's ParamSet::Add* erases the earlier one of its type).
      for (auto it = ps.begin(); it != ps.end(); ++it)
        if (it->name == p.name && it->type == p.type) {
          ps.erase(it);
          break;
        }
      if (p.type == "integer")  // pbrt-v3's parser refuses a fraction for an integer parameter
        for (double x : p.numbers)
          if (x != std::floor(x))
            Fail(decl, stmt.text + ": \"" + Shorten(decl.text) + "\": " + Shorten(std::to_string(x)) +
                           " is not an integer (a fraction for an integer parameter)");
      ps.push_back(std::move(p));
    }
    return ps;
  }

  void Named(const Token& t, std::optional<Stmt>* keep) {
    Stmt st;
    st.kind = t.text;
    st.where = Where(t);
    st.name = String(t);
    st.params = Params(t);
    if (keep) *keep = std::move(st);  // pbrt-v3: a second Film (etc.) replaces the first
  }

  void Include(const Token& t) {
    const std::string name = String(t);
    const std::string path = !name.empty() && name[0] == '/' ? name : folder_ + name;
    if (files_.size() > 32) Fail(t, "Include \"" + Shorten(name) + "\": more than 32 nested includes");
    const std::string key = RealPath(path);
    for (const std::string& k : keys_)
      if (k == key) Fail(t, "Include \"" + Shorten(name) + "\": a cycle (the file is already being read)");
    bool cut = false;
    std::string text = ReadSceneFile(path, Where(t) + ": Include \"" + Shorten(name) + "\": " + path + ": ", &cut);
    totalBytes_ += text.size();
    if (totalBytes_ > kMaxSceneBytes)
      Fail(t, "Include \"" + Shorten(name) + "\": the scene and what it includes exceed " +
                  std::to_string(kMaxSceneBytes >> 20) + " MiB before WorldBegin");
    files_.push_back(std::make_unique<Tokenizer>(std::move(text), path, cut));
    keys_.push_back(key);
  }

  void Statement(const Token& t) {
    const std::string& k = t.text;
    if (k == "Film") return Named(t, &film_);
    if (k == "PixelFilter") return Named(t, &filter_);
    if (k == "Sampler") return Named(t, &sampler_);
    if (k == "Integrator") return Named(t, &integrator_);
    if (k == "Camera" || k == "Accelerator" || k == "Shape" || k == "Material" || k == "MakeNamedMaterial" ||
        k == "MakeNamedMedium" || k == "LightSource" || k == "AreaLightSource" || k == "Attribute")
      return Named(t, nullptr);
    if (k == "Option") {  // pbrt-v4: Option "type name" value
      if (Params(t).size() != 1) Fail(t, "Option: expected one \"type name\" value");
      return;
    }
    if (k == "Texture") {
      String(t);
      String(t);
      return Named(t, nullptr);
    }
    if (k == "Include" || k == "Import") return Include(t);
    if (k == "LookAt") return Numbers(t, 9);
    if (k == "Translate" || k == "Scale") return Numbers(t, 3);
    if (k == "Rotate") return Numbers(t, 4);
    if (k == "TransformTimes") return Numbers(t, 2);
    if (k == "Transform" || k == "ConcatTransform") return Bracketed(t, 16);
    if (k == "CoordinateSystem" || k == "CoordSysTransform" || k == "NamedMaterial" || k == "ObjectBegin" ||
        k == "ObjectInstance" || k == "ColorSpace") {
      String(t);
      return;
    }
    if (k == "MediumInterface") {
      String(t);
      Token second;
      if (NextToken(second) && !second.quoted) Unget(second);
      return;
    }
    if (k == "ActiveTransform") {
      Token a = Required(t, "StartTime, EndTime or All");
      if (a.quoted || (a.text != "StartTime" && a.text != "EndTime" && a.text != "All"))
        Fail(a, "ActiveTransform: expected StartTime, EndTime or All, found " + Quote(a));
      return;
    }
    if (k == "AttributeBegin" || k == "AttributeEnd" || k == "TransformBegin" || k == "TransformEnd" ||
        k == "ObjectEnd" || k == "ReverseOrientation" || k == "Identity" || k == "WorldEnd")
      return;
    Fail(t, "unknown statement " + Quote(t));
  }

  // --- from the statements to the settings ---

  Param* Find(Stmt& st, const std::string& name, const char* type = nullptr) {
    Param* any = nullptr;
    for (Param& p : st.params)
      if (p.name == name) {
        if (!type || p.type == type) return &p;
        if (!any) any = &p;
      }
    return any;
  }
  // pbrt's FindOneFloat / FindOneInt: a parameter of that name and type with
  // exactly one value, else the default. Another type or count is a note
  // (pbrt-v3 ignores it and reports the parameter unused).
  template <typename T>
  std::optional<T> One(Stmt& st, const std::string& name, const std::string& type) {
    Param* p = Find(st, name, type.c_str());
    if (!p) return std::nullopt;
    p->used = true;
    if (p->type != type || p->numbers.size() != 1) {
      s_.notes.push_back(st.where + ": " + st.kind + ": \"" + p->type + " " + name + "\" with " +
                         std::to_string(p->numbers.size() + p->strings.size()) + " value(s) ignored (pbrt reads \"" +
                         type + " " + name + "\" with one value)");
      return std::nullopt;
    }
    const double v = p->numbers[0];
    if constexpr (std::is_same_v<T, int>) {
      if (!(v > double(INT_MIN) - 1 && v < double(INT_MAX) + 1))
        throw InputError(st.where + ": " + st.kind + ": \"integer " + name + "\" out of range");
      return int(v);  // pbrt-v3 converts with int()
    } else {
      return T(v);
    }
  }
  // The other version's names of the filter's parameters are errors.
  void WrongVersionFilterNames(Stmt& p, bool v4) {
    if (v4) {
      std::string mine;
      for (const std::string& n : PbrtOnlyFilterNames(true)) mine += (mine.empty() ? "" : ", ") + n;
      for (const std::string& wrong : PbrtOnlyFilterNames(false))
        if (Param* q = Find(p, wrong))
          throw InputError(p.where + ": PixelFilter: \"" + q->type + " " + wrong + "\" is pbrt-v3's name, in a pbrt-v4 scene (" +
                           mine + ")");
    } else {
      for (const std::string& wrong : PbrtOnlyFilterNames(true))
        if (Find(p, wrong)) throw InputError(p.where + ": PixelFilter: pbrt-v4's \"" + wrong + "\" in a pbrt-v3 scene");
    }
  }
  void Unused(Stmt& st, const std::string& why) {
    for (Param& p : st.params)
      if (!p.used)
        s_.notes.push_back(st.where + ": " + st.kind + " \"" + st.name + "\": \"" + p.type + " " + p.name + "\" " + why);
  }

  void Finish() {
    DecideVersion();
    const bool v4 = s_.pbrtVersion == 4;
    if (film_) FinishFilm(*film_, v4);
    if (filter_) FinishFilter(*filter_, v4);
    if (sampler_) FinishSampler(*sampler_, v4);
    FinishIntegrator(v4);
  }

  // pbrt-v3 or pbrt-v4, from the Film statement, else from the filter's names.
  void DecideVersion() {
    // Film. pbrt-v3 has "image"; pbrt-v4 "rgb", "gbuffer", "spectral".
    if (film_) {
      Stmt& f = *film_;
      if (f.name == "rgb" || f.name == "gbuffer" || f.name == "spectral")
        s_.pbrtVersion = 4;
      else if (f.name != "image")
        throw InputError(f.where + ": Film \"" + Shorten(f.name) + "\": unknown film (pbrt-v3: image; pbrt-v4: rgb, gbuffer, spectral)");
    }
    if (filter_) {
      Stmt& p = *filter_;
      // Without a Film statement (whose type decides), pbrt-v4's filter names do.
      if (!film_)
        for (const std::string& name : PbrtOnlyFilterNames(true))
          if (Find(p, name)) s_.pbrtVersion = 4;
    }
  }

  // Film: the resolution, the crop window, pbrt-v3's luminance clamp and scale.
  void FinishFilm(Stmt& f, bool v4) {
    if (auto x = One<int>(f, "xresolution", "integer")) s_.xresolution = *x, s_.haveResolution = true;
    if (auto y = One<int>(f, "yresolution", "integer")) s_.yresolution = *y, s_.haveResolution = true;
    if (s_.xresolution < 1 || s_.yresolution < 1)
      throw InputError(f.where + ": Film: resolution " + std::to_string(s_.xresolution) + " x " +
                       std::to_string(s_.yresolution) + " is not positive");
    if (Param* c = Find(f, "cropwindow")) {
      c->used = true;
      if (c->type != "float" || c->numbers.size() != 4)
        throw InputError(f.where + ": Film: \"cropwindow\": expected \"float cropwindow\" with 4 values, found \"" +
                         c->type + "\" with " + std::to_string(c->numbers.size() + c->strings.size()));
      float v[4];
      for (int i = 0; i < 4; ++i) v[i] = float(c->numbers[i]);
      for (int i = 0; i < 4; ++i)
        if (!std::isfinite(v[i])) throw InputError(f.where + ": Film: \"cropwindow\" value is not finite");
      auto clamp01 = [](float x) { return x < 0.f ? 0.f : x > 1.f ? 1.f : x; };
      // pbrt-v3's CreateFilm: each pair ordered, then clamped to [0, 1].
      s_.cropWindow = std::array<float, 4>{clamp01(std::min(v[0], v[1])), clamp01(std::max(v[0], v[1])),
                                           clamp01(std::min(v[2], v[3])), clamp01(std::max(v[2], v[3]))};
    }
    if (!v4) {
      s_.maxSampleLuminance = One<float>(f, "maxsampleluminance", "float");
      s_.scale = One<float>(f, "scale", "float");
    } else {
      for (const char* name : {"maxcomponentvalue", "iso", "exposuretime", "whitebalance", "sensor", "pixelbounds"})
        if (Param* p = Find(f, name))
          throw InputError(f.where + ": Film \"" + f.name + "\": \"" + p->type + " " + name +
                           "\" changes the image in a way pbrt-v3's film (and pbrtfilm) cannot reproduce; "
                           "remove it or reconstruct with explicit options");
    }
    for (const char* name : {"filename", "diagonal", "savefp16", "writefp16", "outputfile"})
      if (Param* p = Find(f, name)) {
        p->used = true;
        s_.notes.push_back(f.where + ": Film: \"" + p->type + " " + name + "\" ignored (" +
                           (std::string(name) == "diagonal" ? "the sensor size does not change the pixels"
                                                            : "the output is -o") + ")");
      }
    Unused(f, "is not a film setting pbrtfilm knows; ignored");
  }

  // PixelFilter: its parameters by the spec's names for this version.
  void FinishFilter(Stmt& p, bool v4) {
    s_.haveFilter = true;
    s_.filterName = p.name;
    // pbrt-v3 and pbrt-v4 both name the Lanczos-windowed sinc "sinc"
    // (pbrt-v4's filters.cpp creates LanczosSincFilter for "sinc");
    // "lanczos" is pbrtfilm's alias on its command line, no pbrt name.
    const FilterSpec* spec = nullptr;
    for (const FilterSpec& f : AllFilters())
      if (p.name == f.name) spec = &f;
    if (!spec)
      throw InputError(p.where + ": PixelFilter \"" + Shorten(p.name) + "\": unknown filter (pbrt-v3 and pbrt-v4: " +
                       FilterNameList(true) + ")");
    FilterParams fp = PbrtDefaultFilterParams(spec->kind, v4);
    const char* const* radii = v4 ? kPbrtV4RadiusNames : kPbrtV3RadiusNames;
    if (auto x = One<float>(p, radii[0], "float")) fp.radius.x = *x;
    if (auto y = One<float>(p, radii[1], "float")) fp.radius.y = *y;
    WrongVersionFilterNames(p, v4);
    for (const FilterParamSpec& q : spec->params) {
      const char* name = v4 ? q.pbrtV4Name : q.pbrtV3Name;
      auto v = One<float>(p, name, "float");
      if (!v) continue;
      if (v4 && q.fromPbrtV4) {
        if (!(*v > 0) || !std::isfinite(*v))
          throw InputError(p.where + ": PixelFilter: \"float " + name + "\" must be positive and finite");
        fp.*q.field = q.fromPbrtV4(double(*v));
      } else {
        fp.*q.field = *v;
      }
    }
    try {
      ValidateFilterParams(fp);
    } catch (const UsageError& e) {
      throw InputError(p.where + ": PixelFilter \"" + p.name + "\": " + e.what());
    }
    s_.filter = fp;
    Unused(p, std::string("is not a parameter of the ") + p.name + " filter; ignored");
  }

  // Sampler: its samples per pixel, which give the splat scale pbrt passes
  // to Film::WriteImage.
  void FinishSampler(Stmt& sm, bool v4) {
    s_.sampler = sm.name;
    const std::string& n = sm.name;
    long long spp = 0;
    if (n == "stratified") {
      const int xs = One<int>(sm, "xsamples", "integer").value_or(4), ys = One<int>(sm, "ysamples", "integer").value_or(4);
      spp = (long long)xs * ys;
    } else if (n == "halton" || n == "sobol" || n == "02sequence" || n == "lowdiscrepancy" || n == "maxmindist" ||
               n == "zsobol" || n == "paddedsobol" || n == "pmj02bn") {
      spp = One<int>(sm, "pixelsamples", "integer").value_or(16);
    } else if (n == "random" || n == "independent") {
      spp = One<int>(sm, "pixelsamples", "integer").value_or(4);
    } else {
      throw InputError(sm.where + ": Sampler \"" + Shorten(n) + "\": unknown sampler");
    }
    if (spp < 1) throw InputError(sm.where + ": Sampler \"" + n + "\": " + std::to_string(spp) + " samples per pixel");
    auto roundUpPow2 = [](long long v) {
      long long p = 1;
      while (p < v) p <<= 1;
      return p;
    };
    if (!v4) {
      // pbrt-v3's samplers round some counts: ZeroTwoSequence and Sobol up to
      // a power of two; MaxMinDist at most 2^17 - 1, then up to a power of two.
      if (n == "sobol" || n == "02sequence" || n == "lowdiscrepancy") spp = roundUpPow2(spp);
      if (n == "maxmindist") {
        int log2 = 0;
        while ((1ll << (log2 + 1)) <= spp) ++log2;
        if (log2 >= 17) spp = (1ll << 17) - 1;
        spp = roundUpPow2(spp);
      }
    }
    s_.samplesPerPixel = spp;
  }

  // Integrator: whether it splats, and with what scale.
  void FinishIntegrator(bool v4) {
    if (integrator_) s_.integrator = integrator_->name;
    const std::string where = integrator_ ? integrator_->where : s_.file;
    if (s_.integrator == "sppm")
      throw InputError(where + ": Integrator \"sppm\" writes its image with Film::SetImage: no sample passes through "
                               "the film, so there is no dump to reconstruct");
    if (s_.integrator == "bdpt" && !v4) {
      s_.splatScale = 1.0f / float(s_.samplesPerPixel);
      s_.splatScaleWhy = "1 / " + std::to_string(s_.samplesPerPixel) + " samples per pixel (bdpt, sampler \"" + s_.sampler + "\")";
    } else if (s_.integrator == "mlt" || (v4 && (s_.integrator == "bdpt" || s_.integrator == "pssmlt"))) {
      s_.splatScaleWhy = s_.integrator == "mlt"
                             ? "mlt: pbrt-v3 passes b / mutationsperpixel, with b estimated by the render's bootstrap "
                               "phase and not in the scene: give --splat-scale"
                             : "pbrt-v4's " + s_.integrator + ": give --splat-scale";
    } else {
      s_.splatScale = 1.f;
      s_.splatScaleWhy = "1 (integrator \"" + s_.integrator + "\")";
    }
  }
};

}  // namespace

PbrtScene ParsePbrtScene(const std::string& text, const std::string& name) {
  PbrtScene scene;
  scene.file = name;
  SceneParser(scene, Folder(name)).Run(text, name);
  return scene;
}

PbrtScene ReadPbrtScene(const std::string& path) {
  bool cut = false;
  std::string text = ReadSceneFile(path, path + ": ", &cut);
  PbrtScene scene;
  scene.file = path;
  SceneParser(scene, Folder(path)).Run(std::move(text), path, cut);
  return scene;
}

}  // namespace pbrtfilm
