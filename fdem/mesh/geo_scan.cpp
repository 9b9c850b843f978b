#include "mesh/geo_scan.h"

#include "core/error.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <string_view>

namespace fdem::mesh
{

namespace
{
/// gmsh-language words that start a program, with what they do.
constexpr std::pair<std::string_view, std::string_view> refused[] = {
    {"System", "runs a shell command"},
    {"SystemCall", "runs a shell command"},
    {"NonBlockingSystemCall", "runs a shell command"},
    {"OnelabRun", "starts a ONELAB client program"},
    {"ExternalProcess", "is a mesh size field that runs a shell command"},
    // Commands that write, create or remove files (a file written into a
    // user's folder is as good as a command: a shell profile, a key).
    {"Save", "writes a file"},
    {"Print", "writes a file"},
    {"CreateDir", "creates a folder"},
    {"DeleteFile", "deletes a file"},
    {"RenameFile", "renames a file"},
};

/// Extensions MergeFile reads with a reader of their own, not as a script
/// (gmsh 4.8's Common/OpenFile.cpp), lower case.
constexpr std::string_view data_extensions[] = {
    ".brep", ".rle",     ".brp",  ".iges", ".igs",  ".step", ".stp", ".sat",  ".x_t",  ".xmt_txt",
    ".x_b",  ".xmt_bin", ".unv",  ".vtk",  ".wrl",  ".vrml", ".iv",  ".mesh", ".diff", ".med",
    ".mmed", ".rmed",    ".bdf",  ".nas",  ".dat",  ".p3d",  ".pnm", ".pbm",  ".pgm",  ".ppm",
    ".bmp",  ".jpg",     ".jpeg", ".png",  ".ply2", ".ply",  ".stl"};

/// Headers of the first line by which gmsh reads a file as a mesh.
constexpr std::string_view mesh_headers[] = {"$MeshFormat", "$Comments", "$PTS",
                                             "$NO",         "$PARA",     "$ELM"};

struct Token
{
  enum Kind
  {
    name,
    string,
    other,
    end
  } kind = end;
  std::string text;
  int line = 1;
};

/// gmsh's lexical rules (Parser/Gmsh.l): blanks, // and /* */ comments,
/// strings in " or ' without escapes, identifiers [A-Za-z_][A-Za-z0-9_]*.
class Lexer
{
public:
  explicit Lexer(std::string text) : s_(std::move(text)) {}

  Token next()
  {
    skip_blanks_and_comments();
    Token t;
    t.line = line_;
    if (i_ >= s_.size())
      return t;
    const char c = s_[i_];
    if (c == '"' || c == '\'')
    {
      t.kind = Token::string;
      const std::size_t close = s_.find(c, i_ + 1);
      const std::size_t stop = close == std::string::npos ? s_.size() : close;
      t.text = s_.substr(i_ + 1, stop - i_ - 1);
      line_ += static_cast<int>(std::count(t.text.begin(), t.text.end(), '\n'));
      i_ = std::min(stop + 1, s_.size());
    }
    else if (is_alpha(c))
    {
      t.kind = Token::name;
      const std::size_t b = i_;
      while (i_ < s_.size() &&
             (is_alpha(s_[i_]) || std::isdigit(static_cast<unsigned char>(s_[i_]))))
        ++i_;
      t.text = s_.substr(b, i_ - b);
    }
    else
    {
      t.kind = Token::other;
      t.text = std::string(1, c);
      ++i_;
    }
    return t;
  }

private:
  static bool is_alpha(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }

  void skip_blanks_and_comments()
  {
    while (i_ < s_.size())
    {
      const char c = s_[i_];
      if (c == '\n')
        ++line_, ++i_;
      else if (std::isspace(static_cast<unsigned char>(c)))
        ++i_;
      else if (s_.compare(i_, 2, "//") == 0)
        i_ = std::min(s_.find('\n', i_), s_.size());
      else if (s_.compare(i_, 2, "/*") == 0)
      {
        const std::size_t close = s_.find("*/", i_ + 2);
        const std::size_t stop = close == std::string::npos ? s_.size() : close + 2;
        line_ += static_cast<int>(std::count(s_.begin() + static_cast<std::ptrdiff_t>(i_),
                                             s_.begin() + static_cast<std::ptrdiff_t>(stop), '\n'));
        i_ = stop;
      }
      else
        return;
    }
  }

  std::string s_;
  std::size_t i_ = 0;
  int line_ = 1;
};

std::string read_file(const std::filesystem::path& p)
{
  std::ifstream in(p, std::ios::binary);
  if (!in)
    throw InputError(fmt::format("{}: cannot read the file", p.string()));
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string first_line(const std::filesystem::path& p)
{
  std::ifstream in(p, std::ios::binary);
  std::string line;
  std::getline(in, line);
  return line;
}

bool starts_with_mesh_header(const std::string& line)
{
  return std::any_of(std::begin(mesh_headers), std::end(mesh_headers),
                     [&](std::string_view h) { return line.rfind(h, 0) == 0; });
}

/// Whether gmsh's Merge parses this file as a script.
bool merged_as_script(const std::filesystem::path& p)
{
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (std::find(std::begin(data_extensions), std::end(data_extensions), ext) !=
      std::end(data_extensions))
    return false;
  // Meshes and post-processing views ($PostFormat, $View) start with '$'.
  return first_line(p).rfind('$', 0) != 0;
}

[[noreturn]] void refuse(const std::filesystem::path& file, int line, std::string_view what)
{
  throw InputError(fmt::format("{}:{}: {}; meshing a .geo does not run commands or write files "
                               "unless the model allows it (meshing.allow_commands = true)",
                               file.string(), line, what));
}

void scan(const std::filesystem::path& file, std::set<std::filesystem::path>& seen)
{
  if (!seen.insert(std::filesystem::weakly_canonical(file)).second)
    return; // an include cycle: gmsh's own problem (the time limit ends it)
  Lexer lex(read_file(file));
  for (Token t = lex.next(); t.kind != Token::end; t = lex.next())
  {
    if (t.kind != Token::name)
      continue;
    for (const auto& [word, what] : refused)
      if (t.text == word)
        refuse(file, t.line, fmt::format("'{}' {}", word, what));
    if (t.text == "Printf")
    {
      // Printf(...) > "file" or >> "file" writes a file: a '>' after the
      // closing parenthesis of its arguments.
      int depth = 0;
      Token u = lex.next();
      for (; u.kind != Token::end; u = lex.next())
      {
        if (u.text == "(")
          ++depth;
        else if (u.text == ")" && --depth <= 0)
          break;
        else if (u.text == ";" && depth == 0)
          break;
      }
      if (u.text == ")" && lex.next().text == ">")
        refuse(file, t.line, "'Printf(...) > FILE' writes a file");
      continue;
    }
    const bool include = t.text == "Include";
    if (!include && t.text != "Merge" && t.text != "MergeWithBoundingBox")
      continue;
    const Token arg = lex.next();
    if (arg.kind == Token::other)
      continue; // a variable of that name (Merge = 1), not the command
    if (arg.kind != Token::string || lex.next().text != ";")
      refuse(file, t.line,
             fmt::format("'{}' with a computed file name cannot be checked for commands", t.text));
    std::filesystem::path target(arg.text);
    if (target.is_relative())
      target = file.parent_path() / target;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(target, ec))
      refuse(file, t.line,
             fmt::format("'{}' of {}, which does not exist (a file written while meshing cannot "
                         "be checked for commands)",
                         t.text, target.string()));
    if (include || merged_as_script(target))
      scan(target, seen);
  }
}
} // namespace

void check_geo_commands(const std::filesystem::path& geo)
{
  std::set<std::filesystem::path> seen;
  scan(geo, seen);
}

void check_msh_header(const std::filesystem::path& msh)
{
  const std::string line = first_line(msh);
  if (!starts_with_mesh_header(line))
    throw InputError(fmt::format("{}: not a gmsh mesh: the first line is not $MeshFormat (gmsh "
                                 "would run the file as a .geo script)",
                                 msh.string()));
}

} // namespace fdem::mesh
