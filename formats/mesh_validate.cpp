#include "formats/mesh_validate.h"

#include <assimp/BaseImporter.h>
#include <assimp/importerdesc.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>

#include "formats/error.h"

namespace fs = std::filesystem;

namespace bingrasp {

namespace {

// The longest PLY header we read; real headers are a few hundred bytes.
constexpr size_t kMaxPlyHeader = 64 * 1024;
// More elements than this in one mesh file is refused whatever the file size (2^31 - 1:
// every index downstream is an int).
constexpr uint64_t kMaxElements = 0x7FFFFFFFull;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string ExtensionOf(const std::string& path) {
  return Lower(fs::path(path).extension().string());
}

std::string SupportedList() {
  std::string s;
  for (const auto& e : SupportedMeshExtensions()) s += (s.empty() ? "" : ", ") + e;
  return s;
}

// Reads up to `n` bytes from the start of the file.
std::string ReadHead(const std::string& path, size_t n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the mesh file: " + std::strerror(errno));
  std::string head(n, '\0');
  in.read(head.data(), static_cast<std::streamsize>(n));
  head.resize(static_cast<size_t>(in.gcount()));
  return head;
}

void CheckFileKind(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw InputError(path + ": mesh file not found");
    throw InputError(path + ": cannot access the mesh file: " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path + ": is a directory, not a mesh file");
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path + ": is not a regular file (a FIFO, socket or device?), not a mesh file");
  }
  if (st.st_size == 0) throw InputError(path + ": mesh file is empty");
  if (::access(path.c_str(), R_OK) != 0) {
    throw InputError(path + ": cannot read the mesh file: " + std::strerror(errno));
  }
}

// ---- PLY ----

// A PLY scalar type, resolved once from its header name.
struct PlyType {
  int size = 0;  // bytes; 0: not a PLY type name
  bool is_signed = false, is_float = false;
};

PlyType PlyTypeOf(const std::string& t) {
  if (t == "char" || t == "int8") return {1, true, false};
  if (t == "uchar" || t == "uint8") return {1, false, false};
  if (t == "short" || t == "int16") return {2, true, false};
  if (t == "ushort" || t == "uint16") return {2, false, false};
  if (t == "int" || t == "int32") return {4, true, false};
  if (t == "uint" || t == "uint32") return {4, false, false};
  if (t == "float" || t == "float32") return {4, true, true};
  if (t == "double" || t == "float64") return {8, true, true};
  return {};
}

bool ParseCount(const std::string& s, uint64_t* out) {
  if (s.empty() || s.size() > 19) return false;
  uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<uint64_t>(c - '0');
  }
  *out = v;
  return true;
}

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  uint64_t min_binary_bytes = 0;    // per element: scalars + list counts (lists may be empty)
  uint64_t values = 0;              // per element: scalar and list-count values (ASCII)
  std::vector<bool> is_list;        // per property
  std::vector<PlyType> type;        // per property: its type, or a list's item type
  std::vector<PlyType> count_type;  // per property: a list's count type (size 0: scalar)
};

// One binary PLY value of `type` at `p` as a double (integers exactly up to 2^53).
double PlyBinaryValue(const uint8_t* p, const PlyType& type, bool big_endian) {
  uint8_t b[8];
  for (int i = 0; i < type.size; ++i) b[i] = big_endian ? p[type.size - 1 - i] : p[i];
  auto as = [&](auto v) {
    std::memcpy(&v, b, sizeof(v));
    return static_cast<double>(v);
  };
  if (type.is_float) return type.size == 4 ? as(float{}) : as(double{});
  switch (type.size) {
    case 1:
      return type.is_signed ? as(int8_t{}) : as(uint8_t{});
    case 2:
      return type.is_signed ? as(int16_t{}) : as(uint16_t{});
    default:
      return type.is_signed ? as(int32_t{}) : as(uint32_t{});
  }
}

bool IsNumber(const std::string& t) {
  if (t.empty()) return false;
  char* end = nullptr;
  std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

// ASCII PLY bodies are checked value by value, one element per line as assimp's reader takes
// them: it turns a non-number list count into a face its triangulation step then aborts on
// (ai_assert), and a line holding too few or too many values shifts every element after it
// into the same abort (both found by scripts/fuzz).
void CheckPlyAsciiBody(const std::string& path, size_t header_bytes,
                       const std::vector<PlyElement>& elements) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(header_bytes));
  uint64_t vertices = 0;
  for (const auto& e : elements) {
    if (e.name == "vertex") vertices = e.count;
  }
  std::string line, t;
  for (const auto& e : elements) {
    for (uint64_t i = 0; i < e.count; ++i) {
      auto where = [&] { return "PLY " + e.name + " " + std::to_string(i) + ": "; };
      if (!std::getline(in, line)) throw InputError(path + ": " + where() + "the file ends early");
      std::istringstream values(line);
      auto next = [&] {
        if (!(values >> t)) {
          throw InputError(path + ": " + where() +
                           "its line ends early (ASCII PLY holds one element per line)");
        }
      };
      for (bool list : e.is_list) {
        next();
        if (!list) {
          if (!IsNumber(t)) throw InputError(path + ": " + where() + "'" + t + "' is not a number");
          continue;
        }
        uint64_t n = 0;
        if (!ParseCount(t, &n) || n > 1000000) {
          throw InputError(path + ": " + where() + "list length '" + t + "' is not a count");
        }
        if (e.name == "face" && n < 3)
          throw InputError(path + ": " + where() + "has " + t + " corners (expected 3 or more)");
        for (uint64_t k = 0; k < n; ++k) {
          next();
          uint64_t idx = 0;
          if (e.name == "face" && (!ParseCount(t, &idx) || idx >= vertices)) {
            throw InputError(path + ": " + where() + "vertex index '" + t + "' is not in 0.." +
                             std::to_string(vertices ? vertices - 1 : 0));
          }
          if (!IsNumber(t)) throw InputError(path + ": " + where() + "'" + t + "' is not a number");
        }
      }
      if (values >> t) {
        throw InputError(path + ": " + where() + "its line holds more values than its " +
                         std::to_string(e.is_list.size()) +
                         " properties (ASCII PLY holds one element per line)");
      }
    }
  }
}

// Binary PLY bodies are walked list by list: a list that runs past the end of the file or a
// face index out of range makes assimp's binary reader abort (found by scripts/fuzz).
void CheckPlyBinaryBody(const std::string& path, size_t header_bytes, uint64_t file_size,
                        const std::vector<PlyElement>& elements, bool big_endian) {
  std::ifstream in(path, std::ios::binary);
  std::vector<uint8_t> body(file_size - header_bytes);
  in.seekg(static_cast<std::streamoff>(header_bytes));
  in.read(reinterpret_cast<char*>(body.data()), static_cast<std::streamsize>(body.size()));
  if (!in) throw InputError(path + ": cannot read the PLY body");
  uint64_t vertices = 0;
  for (const auto& e : elements) {
    if (e.name == "vertex") vertices = e.count;
  }
  size_t pos = 0;
  for (const auto& e : elements) {
    for (uint64_t i = 0; i < e.count; ++i) {
      auto fail = [&](const std::string& what) {
        throw InputError(path + ": PLY " + e.name + " " + std::to_string(i) + ": " + what);
      };
      for (size_t k = 0; k < e.is_list.size(); ++k) {
        if (!e.is_list[k]) {
          pos += e.type[k].size;
          if (pos > body.size()) fail("the file ends early");
          continue;
        }
        const size_t count_size = e.count_type[k].size;
        if (pos + count_size > body.size()) fail("the file ends early");
        const double n = PlyBinaryValue(body.data() + pos, e.count_type[k], big_endian);
        pos += count_size;
        if (!(n >= 0 && n <= 1000000 && n == std::floor(n))) fail("list length is not a count");
        if (e.name == "face" && n < 3) fail("has fewer than 3 corners");
        const size_t item_size = e.type[k].size;
        if (n * item_size > body.size() - pos) fail("its list runs past the end of the file");
        if (e.name == "face") {
          if (e.type[k].is_float) fail("vertex indices are not integers");
          for (size_t c = 0; c < static_cast<size_t>(n); ++c) {
            const double idx =
                PlyBinaryValue(body.data() + pos + c * item_size, e.type[k], big_endian);
            if (!(idx >= 0 && idx < static_cast<double>(vertices))) {
              fail("vertex index " + std::to_string(static_cast<long long>(idx)) +
                   " is not in 0.." + std::to_string(vertices ? vertices - 1 : 0));
            }
          }
        }
        pos += static_cast<size_t>(n) * item_size;
      }
    }
  }
}

void CheckPly(const std::string& path, uint64_t file_size) {
  const std::string head = ReadHead(path, kMaxPlyHeader);
  auto fail = [&](const std::string& what) { throw InputError(path + ": PLY " + what); };
  if (head.compare(0, 3, "ply") != 0 || head.size() < 4 || (head[3] != '\n' && head[3] != '\r')) {
    throw InputError(path + ": does not start with 'ply': not a PLY file");
  }
  std::istringstream lines(head);
  std::string line;
  std::string format;
  std::vector<PlyElement> elements;
  size_t header_bytes = 0;
  bool ended = false;
  int line_no = 0;
  while (std::getline(lines, line)) {
    ++line_no;
    if (lines.eof()) break;  // a line cut by the read limit
    header_bytes = static_cast<size_t>(lines.tellg());
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "end_header") {
      ended = true;
      break;
    }
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    if (key == "format") {
      words >> format;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        fail(where + "unknown format '" + format + "'");
    } else if (key == "element") {
      PlyElement e;
      std::string count;
      words >> e.name >> count;
      if (!ParseCount(count, &e.count))
        fail(where + "element count '" + count + "' is not a number");
      if (e.count > kMaxElements) {
        fail(where + "declares " + count + " " + e.name + " elements, more than bingrasp reads");
      }
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) fail(where + "property before any element");
      std::string type;
      words >> type;
      PlyElement& e = elements.back();
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type;
        const PlyType count = PlyTypeOf(count_type), item = PlyTypeOf(item_type);
        if (!count.size || !item.size)
          fail(where + "unknown list type '" + count_type + " " + item_type + "'");
        e.min_binary_bytes += count.size;
        e.is_list.push_back(true);
        e.type.push_back(item);
        e.count_type.push_back(count);
      } else {
        const PlyType scalar = PlyTypeOf(type);
        if (!scalar.size) fail(where + "unknown property type '" + type + "'");
        e.min_binary_bytes += scalar.size;
        e.is_list.push_back(false);
        e.type.push_back(scalar);
        e.count_type.push_back(PlyType{});
      }
      e.values += 1;
    } else if (key != "comment" && key != "obj_info" && key != "ply" && !key.empty()) {
      fail(where + "unknown keyword '" + key + "' (is the end_header line missing?)");
    }
  }
  if (!ended) {
    fail(head.size() >= kMaxPlyHeader ? "header has no end_header line in its first 64 KiB"
                                      : "header has no end_header line (truncated file?)");
  }
  if (format.empty()) fail("header has no format line");
  const uint64_t body = file_size - header_bytes;
  uint64_t need = 0;
  for (const auto& e : elements) {
    if (e.count > 0 && e.values == 0) fail("element '" + e.name + "' has no properties");
    // Per element at least its binary size, or in ASCII one digit and one separator per value.
    const uint64_t per = format == "ascii" ? 2 * e.values : e.min_binary_bytes;
    need += e.count * per;  // <= 2^31 * 2^16 * 8: no overflow
  }
  if (format == "ascii" && need > 0) need -= 1;  // the last value needs no separator
  if (need > body) {
    std::string counts;
    for (const auto& e : elements)
      counts += (counts.empty() ? "" : ", ") + std::to_string(e.count) + " " + e.name;
    fail("header declares " + counts + " (at least " + std::to_string(need) +
         " bytes of data) but the file holds " + std::to_string(body) +
         " bytes after its header (truncated or corrupt)");
  }
  if (format == "ascii") {
    CheckPlyAsciiBody(path, header_bytes, elements);
  } else {
    CheckPlyBinaryBody(path, header_bytes, file_size, elements, format == "binary_big_endian");
  }
}

// ---- COLLADA ----

// "COLLADA line N" of byte `i` of the document, for messages.
std::string DaeLine(const std::string& text, size_t i) {
  return "COLLADA line " + std::to_string(1 + std::count(text.begin(), text.begin() + i, '\n'));
}

// The value of attribute `name` in the tag text `tag` (after whitespace, either quotes), or
// false.
bool DaeAttribute(const std::string& tag, const std::string& name, std::string* value) {
  const std::string key = name + "=";
  for (size_t k = tag.find(key); k != std::string::npos; k = tag.find(key, k + 1)) {
    const size_t q = k + key.size();
    if (k == 0 || !std::isspace(static_cast<unsigned char>(tag[k - 1])) || q >= tag.size() ||
        (tag[q] != '"' && tag[q] != '\'')) {
      continue;
    }
    const size_t close = tag.find(tag[q], q + 1);
    if (close == std::string::npos) return false;
    *value = tag.substr(q + 1, close - q - 1);
    return true;
  }
  return false;
}

// The number lists (<float_array>, <int_array>, <p>, <vcount>, <v>) hold numbers only:
// assimp's reader ran for minutes on a <p> holding "1PK\x03\x04" (found by scripts/fuzz).
// The arrays (<float_array>, <int_array>, <Name_array>, <IDREF_array>, <bool_array>) carry
// the count="N" attribute the schema requires, and hold exactly N values: assimp's reader
// read through a null pointer on a <float_array> whose count attribute was misspelt (found by
// scripts/fuzz). The transforms hold their fixed number of values (<matrix> 16, <translate>
// and <scale> 3, <rotate> 4, <lookat> 9, <skew> 7): a short <matrix> made assimp's reader
// throw and leak the scene it had built.
void CheckDaeNumberLists(const std::string& path, const std::string& text) {
  struct List {
    const char* name;
    bool numbers;  // numbers only, else any whitespace-separated tokens
    bool real;     // floats, else integers
    bool counted;  // an array: count="N" holds its number of values
    int fixed;     // > 0: exactly this many values
  };
  static const List kLists[] = {
      {"float_array", true, true, true, 0},  {"int_array", true, false, true, 0},
      {"Name_array", false, false, true, 0}, {"IDREF_array", false, false, true, 0},
      {"bool_array", false, false, true, 0}, {"p", true, false, false, 0},
      {"vcount", true, false, false, 0},     {"v", true, false, false, 0},
      {"matrix", true, true, false, 16},     {"translate", true, true, false, 3},
      {"scale", true, true, false, 3},       {"rotate", true, true, false, 4},
      {"lookat", true, true, false, 9},      {"skew", true, true, false, 7}};
  for (const List& list : kLists) {
    const std::string tag = std::string("<") + list.name;
    for (size_t at = text.find(tag); at != std::string::npos; at = text.find(tag, at + 1)) {
      const size_t after = at + tag.size();
      if (after >= text.size() ||
          (text[after] != '>' && !std::isspace(static_cast<unsigned char>(text[after])) &&
           text[after] != '/')) {
        continue;
      }
      const size_t open_end = text.find('>', after);
      if (open_end == std::string::npos) break;
      const bool empty_element = text[open_end - 1] == '/';
      const size_t end =
          empty_element ? open_end + 1 : std::min(text.find('<', open_end + 1), text.size());
      uint64_t values = 0;
      bool in_value = false;
      for (size_t i = open_end + 1; i < end; ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (std::isspace(c)) {
          in_value = false;
          continue;
        }
        if (!in_value) ++values;
        in_value = true;
        if (!list.numbers || std::isdigit(c) || c == '-' || c == '+' ||
            (list.real && (c == '.' || c == 'e' || c == 'E'))) {
          continue;
        }
        const std::string shown =
            std::isprint(c) ? "'" + std::string(1, c) + "'" : "byte " + std::to_string(c);
        throw InputError(path + ": " + DaeLine(text, i) + ": <" + list.name +
                         "> holds a character that is not part of a number (" + shown +
                         "): expected " + (list.real ? "numbers" : "integers") +
                         " separated by spaces");
      }
      if (list.fixed > 0 && values != static_cast<uint64_t>(list.fixed)) {
        throw InputError(path + ": " + DaeLine(text, at) + ": <" + list.name + "> holds " +
                         std::to_string(values) + " values, expected " +
                         std::to_string(list.fixed));
      }
      if (!list.counted) continue;
      // The count attribute (not e.g. "point_count").
      const std::string open_tag = text.substr(after, open_end - after);
      std::string declared_text;
      const bool has_count = DaeAttribute(open_tag, "count", &declared_text);
      uint64_t declared = 0;
      if (!has_count || !ParseCount(declared_text, &declared)) {
        throw InputError(path + ": " + DaeLine(text, at) + ": <" + list.name +
                         "> has no count=\"N\" attribute (COLLADA requires one on every array)");
      }
      if (declared != values) {
        throw InputError(path + ": " + DaeLine(text, at) + ": <" + list.name +
                         "> declares count=\"" + std::to_string(declared) + "\" but holds " +
                         std::to_string(values) + " values (truncated or corrupt)");
      }
    }
  }
}

// What assimp's reader assumes of the document's structure (each found by probing it under
// ASan): every <polylist> has its <vcount> (else a null read); the node graph (nesting and
// <instance_node>) has no cycle and nests at most 1000 deep (a node instancing itself recursed
// until the stack overflowed).
void CheckDaeStructure(const std::string& path, const std::string& text) {
  for (size_t at = text.find("<polylist"); at != std::string::npos;
       at = text.find("<polylist", at + 1)) {
    const size_t end = text.find("</polylist", at);
    const size_t vcount = text.find("<vcount", at);
    if (vcount == std::string::npos || (end != std::string::npos && vcount > end)) {
      throw InputError(path + ": " + DaeLine(text, at) +
                       ": <polylist> has no <vcount> (the number of vertices of each polygon)");
    }
  }
  // Nodes by id; edges from a node to the nodes nested in it and to those it instances.
  std::map<std::string, std::vector<std::string>> edges;
  std::vector<std::string> open;  // ids of the nodes enclosing the scan position
  constexpr size_t kMaxDepth = 1000;
  int anonymous = 0;
  for (size_t at = text.find('<'); at != std::string::npos; at = text.find('<', at + 1)) {
    const bool closing = at + 1 < text.size() && text[at + 1] == '/';
    const size_t name_begin = at + (closing ? 2 : 1);
    size_t name_end = name_begin;
    while (name_end < text.size() &&
           (std::isalnum(static_cast<unsigned char>(text[name_end])) || text[name_end] == '_')) {
      ++name_end;
    }
    const std::string name = text.substr(name_begin, name_end - name_begin);
    if (name != "node" && name != "instance_node") continue;
    const size_t tag_end = text.find('>', name_end);
    if (tag_end == std::string::npos) break;
    const std::string tag = text.substr(name_end, tag_end - name_end);
    const bool self_closing = !tag.empty() && tag.back() == '/';
    if (name == "node") {
      if (closing) {
        if (!open.empty()) open.pop_back();
        continue;
      }
      std::string id;
      if (!DaeAttribute(tag, "id", &id)) id = "\n#" + std::to_string(anonymous++);
      if (!open.empty()) edges[open.back()].push_back(id);
      edges[id];
      if (self_closing) continue;
      open.push_back(id);
      if (open.size() > kMaxDepth) {
        throw InputError(path + ": " + DaeLine(text, at) + ": nodes nested deeper than " +
                         std::to_string(kMaxDepth));
      }
    } else if (!closing && !open.empty()) {
      std::string url;
      if (DaeAttribute(tag, "url", &url) && !url.empty() && url[0] == '#') {
        edges[open.back()].push_back(url.substr(1));
      }
    }
  }
  // Depth-first search for a cycle (iterative: the graph may be deep).
  std::map<std::string, int> state;  // 0 unseen, 1 on the path, 2 done
  for (const auto& [root, unused] : edges) {
    if (state[root] != 0) continue;
    std::vector<std::pair<std::string, size_t>> stack = {{root, 0}};
    state[root] = 1;
    while (!stack.empty()) {
      auto& [node, next] = stack.back();
      const auto it = edges.find(node);
      if (it == edges.end() || next >= it->second.size()) {
        state[node] = 2;
        stack.pop_back();
        continue;
      }
      const std::string child = it->second[next++];
      const int s = state[child];
      if (s == 1) {
        throw InputError(path + ": COLLADA node '" + child +
                         "' contains itself (through <instance_node> or nesting): the scene "
                         "graph must not loop");
      }
      if (s == 0) {
        state[child] = 1;
        stack.emplace_back(child, 0);
      }
    }
  }
}

// Every count="N" attribute (arrays, accessors, primitives) is at most the file's size: each
// counted value takes at least one byte of text. assimp's reader allocates what a count
// declares first: count="1299...9" ran it out of memory (found by scripts/fuzz).
void CheckDae(const std::string& path, uint64_t file_size) {
  if (ReadHead(path, 4096).find("<COLLADA") == std::string::npos)
    throw InputError(path + ": not a COLLADA file (no <COLLADA> element at its start)");
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "count=\"";
  for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
    const size_t begin = at + key.size(), end = text.find('"', begin);
    uint64_t n = 0;
    const std::string value = text.substr(begin, end == std::string::npos ? 20 : end - begin);
    if (!ParseCount(value, &n) || n > file_size) {
      throw InputError(path + ": " + DaeLine(text, at) + ": count=\"" + value.substr(0, 20) +
                       (value.size() > 20 ? "..." : "") + "\" is not a count this " +
                       std::to_string(file_size) + "-byte file can hold (truncated or corrupt)");
    }
  }
  CheckDaeNumberLists(path, text);
  CheckDaeStructure(path, text);
}

// ---- GLB ----

// The binary glTF header (magic, declared length within the file) and its chunks.
void CheckGlb(const std::string& path, const std::string& head, uint64_t size) {
  uint32_t length = 0;
  if (head.size() >= 12) std::memcpy(&length, head.data() + 8, 4);
  if (head.compare(0, 4, "glTF") != 0) throw InputError(path + ": not a GLB file (no glTF magic)");
  if (length > size) {
    throw InputError(path + ": GLB declares " + std::to_string(length) +
                     " bytes but the file has " + std::to_string(size) + " (truncated)");
  }
  // Each chunk (8-byte header, then its data) ends within the declared length: assimp's
  // reader allocates what a chunk declares first (a 2 GB JSON chunk in a 656-byte file).
  std::ifstream in(path, std::ios::binary);
  for (uint64_t at = 12; at + 8 <= length;) {
    uint32_t chunk = 0;
    in.seekg(static_cast<std::streamoff>(at));
    in.read(reinterpret_cast<char*>(&chunk), 4);
    if (!in) break;
    if (at + 8 + static_cast<uint64_t>(chunk) > length) {
      throw InputError(path + ": GLB chunk at byte " + std::to_string(at) + " declares " +
                       std::to_string(chunk) + " bytes, past the file's " + std::to_string(length) +
                       " (truncated or corrupt)");
    }
    at += 8 + static_cast<uint64_t>(chunk);
  }
}

// ---- STL ----

// ASCII STL: every facet holds exactly three "vertex x y z" lines. A facet with two or four, or a
// vertex with two numbers, made assimp's reader throw and leak what it had read (ASan's leak
// check, probing it with malformed variants of the fuzz seed).
void CheckStlAscii(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  int line_no = 0, vertices = -1, facet_line = 0;  // vertices < 0: outside a facet
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream words(line);
    std::string w;
    if (!(words >> w)) continue;
    w = Lower(w);
    const std::string where = path + ": ASCII STL line " + std::to_string(line_no) + ": ";
    if (w == "facet") {
      if (vertices >= 0) throw InputError(where + "a facet begins inside another (no endfacet)");
      vertices = 0;
      facet_line = line_no;
    } else if (w == "vertex") {
      if (vertices < 0) throw InputError(where + "a vertex outside any facet");
      int numbers = 0;
      for (std::string v; words >> v; ++numbers) {
        if (!IsNumber(v)) throw InputError(where + "'" + v + "' is not a number");
      }
      if (numbers != 3) {
        throw InputError(where + "a vertex with " + std::to_string(numbers) +
                         " coordinates (expected x y z)");
      }
      ++vertices;
    } else if (w == "endfacet") {
      if (vertices != 3) {
        throw InputError(path + ": ASCII STL line " + std::to_string(facet_line) +
                         ": a facet with " + std::to_string(std::max(vertices, 0)) +
                         " vertices (expected 3)");
      }
      vertices = -1;
    }
  }
  if (vertices >= 0) {
    throw InputError(path + ": ASCII STL line " + std::to_string(facet_line) +
                     ": a facet without endfacet (truncated)");
  }
}

void CheckStl(const std::string& path, uint64_t file_size) {
  const std::string head = ReadHead(path, 4096);
  uint32_t count = 0;
  if (head.size() >= 84) std::memcpy(&count, head.data() + 80, 4);  // little-endian hosts
  const bool binary_size_matches =
      file_size >= 84 && 84 + 50 * static_cast<uint64_t>(count) == file_size;
  size_t b = 0;
  while (b < head.size() && std::isspace(static_cast<unsigned char>(head[b]))) ++b;
  const bool says_solid = Lower(head.substr(b, 5)) == "solid";
  if (binary_size_matches) {
    if (count == 0) throw InputError(path + ": binary STL with 0 triangles");
    return;
  }
  if (says_solid && head.find('\0') == std::string::npos) {  // ASCII STL
    CheckStlAscii(path);
    return;
  }
  if (file_size < 84) {
    throw InputError(path + ": binary STL shorter than its 84-byte header (" +
                     std::to_string(file_size) + " bytes)");
  }
  throw InputError(path + ": binary STL declares " + std::to_string(count) + " triangles (" +
                   std::to_string(84 + 50 * static_cast<uint64_t>(count)) +
                   " bytes) but the file has " + std::to_string(file_size) +
                   " bytes (truncated or corrupt)");
}

// ---- OFF: parsed here in full, since assimp clamps out-of-range face indices silently ----

// Next line that is neither blank nor a comment, split into words.
bool NextWords(std::istream& in, std::vector<std::string>* words, int* line_no) {
  std::string line;
  while (std::getline(in, line)) {
    ++*line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ws(line);
    words->clear();
    for (std::string w; ws >> w;) words->push_back(w);
    if (!words->empty()) return true;
  }
  return false;
}

void CheckOff(const std::string& path, uint64_t file_size) {
  std::ifstream in(path, std::ios::binary);
  auto fail = [&](int line, const std::string& what) {
    throw InputError(path + ":" + std::to_string(line) + ": OFF " + what);
  };
  std::vector<std::string> w;
  int line_no = 0;
  if (!NextWords(in, &w, &line_no)) throw InputError(path + ": OFF file holds nothing");
  const std::string magic = w[0];
  static const std::set<std::string> kMagic = {"OFF", "COFF", "NOFF", "CNOFF"};
  if (!kMagic.count(magic)) throw InputError(path + ": does not start with 'OFF': not an OFF file");
  if (w.size() > 1 && Lower(w[1]) == "binary") fail(line_no, "binary OFF is not supported");
  std::vector<std::string> counts(w.begin() + 1, w.end());
  if (counts.empty()) {
    if (!NextWords(in, &w, &line_no)) fail(line_no, "header lacks the vertex and face counts");
    counts = w;
  }
  uint64_t nv = 0, nf = 0;
  if (counts.size() < 2 || !ParseCount(counts[0], &nv) || !ParseCount(counts[1], &nf))
    fail(line_no, "header needs 'vertices faces [edges]' counts");
  // A vertex line holds at least "0 0 0\n", a face line at least "3 0 0 0\n".
  if (nv > kMaxElements || nf > kMaxElements || 6 * nv + 8 * nf > file_size + 1) {
    fail(line_no, "declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
                      " faces, more than the file's " + std::to_string(file_size) +
                      " bytes can hold");
  }
  for (uint64_t v = 0; v < nv; ++v) {
    if (!NextWords(in, &w, &line_no))
      fail(line_no, "ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
    if (w.size() < 3) fail(line_no, "vertex line needs x y z");
  }
  for (uint64_t f = 0; f < nf; ++f) {
    if (!NextWords(in, &w, &line_no))
      fail(line_no, "ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    uint64_t n = 0;
    if (!ParseCount(w[0], &n) || n < 3 || n > 9) {
      fail(line_no,
           "face " + std::to_string(f + 1) + " has corner count '" + w[0] + "' (expected 3 to 9)");
    }
    if (w.size() < n + 1) fail(line_no, "face " + std::to_string(f + 1) + " lists too few indices");
    for (uint64_t k = 1; k <= n; ++k) {
      uint64_t idx = 0;
      if (!ParseCount(w[k], &idx) || idx >= nv) {
        fail(line_no, "face " + std::to_string(f + 1) + " uses vertex index " + w[k] +
                          " but the file declares " + std::to_string(nv) +
                          " vertices (indices 0.." + std::to_string(nv ? nv - 1 : 0) + ")");
      }
    }
  }
}

// ---- OBJ: a missing material library is worth a warning (assimp uses a default) ----

void CheckObj(const std::string& path, std::vector<std::string>* warnings) {
  std::ifstream in(path, std::ios::binary);
  const fs::path dir = fs::path(path).parent_path();
  std::string line;
  std::set<std::string> seen;
  while (std::getline(in, line)) {
    if (line.compare(0, 7, "mtllib ") != 0 && line.compare(0, 7, "mtllib\t") != 0) continue;
    std::string name = line.substr(7);
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    size_t b = 0;
    while (b < name.size() && std::isspace(static_cast<unsigned char>(name[b]))) ++b;
    name = name.substr(b);
    if (name.empty() || !seen.insert(name).second) continue;
    std::error_code ec;
    const fs::path mtl = fs::path(name).is_absolute() ? fs::path(name) : dir / name;
    if (!fs::is_regular_file(mtl, ec)) {
      warnings->push_back("material library '" + name + "' (mtllib) not found next to " + path +
                          ": its materials get the default grey");
    }
  }
}

}  // namespace

const std::vector<std::string>& SupportedMeshExtensions() {
  static const std::vector<std::string> kExt = {".obj",  ".stl", ".ply", ".off",
                                                ".gltf", ".glb", ".dae"};
  return kExt;
}

void CheckMeshFile(const std::string& path, std::vector<std::string>* warnings) {
  CheckFileKind(path);
  const std::string ext = ExtensionOf(path);
  const auto& ok = SupportedMeshExtensions();
  if (std::find(ok.begin(), ok.end(), ext) == ok.end()) {
    throw InputError(path + ": unsupported mesh format '" + (ext.empty() ? "(no extension)" : ext) +
                     "' (supported: " + SupportedList() + ")");
  }
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  const std::string head = ReadHead(path, 512);
  if (head.compare(0, 4, "PK\x03\x04") == 0) {
    throw InputError(path + ": unsupported mesh format: a ZIP archive (3MF, AMF or ZAE?) named " +
                     ext + " (supported: " + SupportedList() + ")");
  }
  if (ext == ".ply") {
    CheckPly(path, size);
  } else if (ext == ".stl") {
    CheckStl(path, size);
  } else if (ext == ".off") {
    CheckOff(path, size);
  } else if (ext == ".obj") {
    if (warnings) CheckObj(path, warnings);
  } else if (ext == ".glb") {
    CheckGlb(path, head, size);
  } else if (ext == ".gltf") {
    size_t b = head.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
    while (b < head.size() && std::isspace(static_cast<unsigned char>(head[b]))) ++b;
    if (b >= head.size() || head[b] != '{')
      throw InputError(path + ": not a glTF file (JSON object expected)");
  } else if (ext == ".dae") {
    CheckDae(path, size);
  }
}

void RestrictToSupportedImporters(Assimp::Importer* importer) {
  std::vector<Assimp::BaseImporter*> drop;
  for (size_t i = 0; i < importer->GetImporterCount(); ++i) {
    const aiImporterDesc* desc = importer->GetImporterInfo(i);
    bool keep = false;
    if (desc && desc->mFileExtensions) {
      std::istringstream exts(desc->mFileExtensions);
      for (std::string e; exts >> e;) {
        const auto& ok = SupportedMeshExtensions();
        if (std::find(ok.begin(), ok.end(), "." + Lower(e)) != ok.end()) keep = true;
      }
    }
    if (!keep) drop.push_back(importer->GetImporter(i));
  }
  // The importer owns its built-in readers and deletes only those still registered.
  for (Assimp::BaseImporter* imp : drop) {
    if (imp && importer->UnregisterLoader(imp) == AI_SUCCESS) delete imp;
  }
}

}  // namespace bingrasp
