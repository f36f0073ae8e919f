#include "common/dataset/dataset.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "common/util/status_macros.h"
#include "common/util/strings.h"

namespace oldex::dataset {
namespace {

using iti::Attribute;
using iti::AttributeKind;
using iti::Schema;

using Field = CsvCell;

// Where an error is: "file:line:column: ".
struct Where {
  const std::string* path;
  std::size_t line;
  absl::Status Error(std::size_t column, const std::string& what) const {
    return absl::InvalidArgumentError(absl::StrCat(*path, ":", line, ":", column, ": ", what));
  }
};

// CheckText drops a UTF-8 byte-order mark before the first line, and makes any line that is
// not UTF-8 text an error at its first bad byte: names and symbols travel as UTF-8 (JSON,
// protobuf), so a Latin-1 file is refused here rather than failing, or being altered, later.
absl::Status CheckText(std::vector<std::string>& lines, const std::string& path) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (!lines.empty() && lines[0].starts_with(kBom)) lines[0].erase(0, kBom.size());
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::optional<std::size_t> at = util::Utf8ErrorAt(lines[i]);
    if (!at) continue;
    const auto byte = static_cast<unsigned char>(lines[i][*at]);
    return Where{&path, i + 1}.Error(
        *at + 1, byte == 0 ? std::string("a NUL byte; the file is not text")
                           : absl::StrCat("byte 0x", absl::Hex(byte, absl::kZeroPad2),
                                          " is not UTF-8 text (save the file as UTF-8)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> ReadLines(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the file"));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
  }
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read error"));
  OLDEX_RETURN_IF_ERROR(CheckText(lines, path));
  return lines;
}

// SplitLines: `text` cut at '\n', a '\r' before it dropped (as ReadLines reads a file).
std::vector<std::string> SplitLines(std::string_view text) {
  std::vector<std::string> lines;
  while (!text.empty()) {
    const std::size_t end = std::min(text.find('\n'), text.size());
    std::string line(text.substr(0, end));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    text.remove_prefix(std::min(end + 1, text.size()));
  }
  return lines;
}

// SplitFields splits at commas outside quotes ('…' or "…"), trimming blanks.  Quotes are
// removed.  An unterminated quote is an error.
absl::StatusOr<std::vector<Field>> SplitFields(std::string_view line, const Where& where) {
  std::vector<Field> out;
  std::size_t i = 0;
  while (true) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    Field f{"", i + 1};
    if (i < line.size() && (line[i] == '\'' || line[i] == '"')) {
      const char q = line[i++];
      const std::size_t close = line.find(q, i);
      if (close == std::string_view::npos) return where.Error(f.column, "unterminated quote");
      f.text = std::string(line.substr(i, close - i));
      i = close + 1;
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i < line.size() && line[i] != ',') {
        return where.Error(i + 1, "expected ',' after a quoted value");
      }
    } else {
      const std::size_t comma = std::min(line.find(',', i), line.size());
      f.text = std::string(util::Trim(line.substr(i, comma - i)));
      i = comma;
    }
    out.push_back(std::move(f));
    if (i >= line.size()) break;
    ++i;  // the comma
  }
  return out;
}

std::string StripComment(std::string_view line, char marker) {
  const std::size_t at = line.find(marker);
  return std::string(util::Trim(line.substr(0, at)));
}

// Builder turns rows of fields into instances under a schema that may grow (classes, symbols).
class Builder {
 public:
  Builder(Schema schema, bool grow) : schema_(std::move(schema)), grow_(grow) {}

  // Add one row: `values` parallel to the attributes, `label` the class text.
  absl::Status Add(const std::vector<const Field*>& values, const Field& label,
                   const Where& where) {
    iti::Instance x;
    x.values.resize(values.size());
    for (std::size_t a = 0; a < values.size(); ++a) {
      const Field& f = *values[a];
      if (IsMissingText(f.text)) {
        x.values[a] = iti::kMissing;
        continue;
      }
      const Attribute& attr = schema_.attributes()[a];
      if (attr.kind == AttributeKind::kNumeric) {
        const std::optional<double> v = ParseNumber(f.text);
        if (!v) {
          return where.Error(f.column, absl::StrCat("expected a number for '", attr.name,
                                                    "', got '", f.text, "'"));
        }
        x.values[a] = *v;
      } else {
        std::optional<std::uint32_t> s = attr.SymbolIndex(f.text);
        if (!s && grow_) s = schema_.AddSymbol(a, f.text);
        if (!s) {
          return where.Error(f.column,
                             absl::StrCat("'", f.text, "' is not a value of '", attr.name, "'"));
        }
        x.values[a] = *s;
      }
    }
    if (IsMissingText(label.text)) return where.Error(label.column, "the class is missing");
    std::optional<iti::ClassId> c = schema_.ClassIndex(label.text);
    if (!c && grow_) c = schema_.AddClass(label.text);
    if (!c) return where.Error(label.column, absl::StrCat("unknown class '", label.text, "'"));
    x.label = *c;
    data_.instances.push_back(std::move(x));
    data_.lines.push_back(where.line);
    return absl::OkStatus();
  }

  Dataset Finish() && {
    data_.schema = std::move(schema_);
    return std::move(data_);
  }

 private:
  Schema schema_;
  bool grow_;
  Dataset data_;
};

// Rows of `lines` from `first` on, each split into exactly `width` fields, after `clean`.
template <typename Clean, typename Row>
absl::Status ForEachRow(const std::vector<std::string>& lines, std::size_t first, std::size_t width,
                        const std::string& path, const Clean& clean, const Row& row) {
  for (std::size_t i = first; i < lines.size(); ++i) {
    const std::string text = clean(lines[i]);
    if (text.empty()) continue;
    const Where where{&path, i + 1};
    OLDEX_ASSIGN_OR_RETURN(std::vector<Field> fields, SplitFields(text, where));
    if (fields.size() != width) {
      return where.Error(1, absl::StrCat("expected ", width, " values, found ", fields.size()));
    }
    OLDEX_RETURN_IF_ERROR(row(fields, where));
  }
  return absl::OkStatus();
}

// --- C4.5 --------------------------------------------------------------------------------------

std::string DefaultNamesPath(const std::string& data_path) {
  const std::filesystem::path p(data_path);
  const std::filesystem::path stem_names = p.parent_path() / (p.stem().string() + ".names");
  if (std::filesystem::exists(stem_names)) return stem_names.string();
  return (p.parent_path() / "names").string();
}

std::string ChopPeriod(std::string s) {
  s = std::string(util::Trim(s));
  if (!s.empty() && s.back() == '.') s.pop_back();
  return std::string(util::Trim(s));
}

struct NamesFile {
  Schema schema;
  std::vector<bool> ignored;  // per data column: dropped
};

absl::StatusOr<NamesFile> ReadNames(const std::string& path) {
  OLDEX_ASSIGN_OR_RETURN(std::vector<std::string> lines, ReadLines(path));
  NamesFile out;
  std::vector<Attribute> attributes;
  std::vector<std::string> classes;
  bool have_classes = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string text = StripComment(lines[i], '|');
    if (text.empty()) continue;
    const Where where{&path, i + 1};
    if (!have_classes) {
      OLDEX_ASSIGN_OR_RETURN(std::vector<Field> fields, SplitFields(ChopPeriod(text), where));
      for (Field& f : fields) {
        if (f.text.empty()) return where.Error(f.column, "empty class name");
        classes.push_back(std::move(f.text));
      }
      have_classes = true;
      continue;
    }
    const std::size_t colon = text.find(':');
    if (colon == std::string::npos) {
      return where.Error(1, "expected 'name: continuous.' or 'name: value, value.'");
    }
    std::string name(util::Trim(text.substr(0, colon)));
    const std::string kind = ChopPeriod(text.substr(colon + 1));
    if (name.empty()) return where.Error(1, "empty attribute name");
    if (kind == "continuous") {
      attributes.push_back(Attribute::Numeric(std::move(name)));
      out.ignored.push_back(false);
    } else if (kind == "ignore") {
      out.ignored.push_back(true);
    } else {
      OLDEX_ASSIGN_OR_RETURN(std::vector<Field> fields, SplitFields(kind, where));
      std::vector<std::string> symbols;
      for (Field& f : fields) symbols.push_back(std::move(f.text));
      attributes.push_back(Attribute::Symbolic(std::move(name), std::move(symbols)));
      out.ignored.push_back(false);
    }
  }
  if (!have_classes) return absl::InvalidArgumentError(absl::StrCat(path, ": no class line"));
  out.schema = Schema(std::move(attributes), std::move(classes));
  const absl::Status valid = out.schema.Validate();
  if (!valid.ok()) return absl::InvalidArgumentError(absl::StrCat(path, ": ", valid.message()));
  return out;
}

absl::StatusOr<Dataset> ReadC45(const std::string& path, const ReadOptions& options,
                                const Schema* like) {
  const std::string names_path =
      options.names_path.empty() ? DefaultNamesPath(path) : options.names_path;
  OLDEX_ASSIGN_OR_RETURN(NamesFile names, ReadNames(names_path));
  if (like && like->attributes() != names.schema.attributes()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": its names file does not match the training data's attributes"));
  }
  OLDEX_ASSIGN_OR_RETURN(std::vector<std::string> lines, ReadLines(path));
  Builder builder(like ? *like : names.schema, like != nullptr);
  const std::size_t width = names.ignored.size() + 1;
  OLDEX_RETURN_IF_ERROR(ForEachRow(
      lines, 0, width, path, [](const std::string& l) { return ChopPeriod(StripComment(l, '|')); },
      [&](const std::vector<Field>& fields, const Where& where) {
        std::vector<const Field*> values;
        for (std::size_t c = 0; c + 1 < fields.size(); ++c) {
          if (!names.ignored[c]) values.push_back(&fields[c]);
        }
        return builder.Add(values, fields.back(), where);
      }));
  return std::move(builder).Finish();
}

// --- CSV -----------------------------------------------------------------------------------------

absl::StatusOr<Dataset> ReadCsv(const std::string& path, const ReadOptions& options,
                                const Schema* like) {
  OLDEX_ASSIGN_OR_RETURN(CsvTable table, ReadCsvTable(path));
  const std::vector<Field>& header = table.header;
  const Where header_where{&path, table.header_line};
  std::size_t class_col = header.size() - 1;
  if (!options.class_column.empty()) {
    const std::optional<std::size_t> c = table.Column(options.class_column);
    if (!c) {
      return header_where.Error(1, absl::StrCat("no column named '", options.class_column, "'"));
    }
    class_col = *c;
  } else if (like) {
    // A test file's class column is the one column that is not a training attribute.
    std::vector<std::string> others;
    for (std::size_t c = 0; c < header.size(); ++c) {
      if (!like->AttributeIndex(header[c].text)) {
        class_col = c;
        others.push_back(absl::StrCat("'", header[c].text, "'"));
      }
    }
    if (others.empty()) {
      return header_where.Error(
          1, "no class column: every column is an attribute of the training data");
    }
    if (others.size() > 1) {
      return header_where.Error(
          1, absl::StrCat("columns ", absl::StrJoin(others, ", "),
                          " are not attributes of the training data; say which is the class "
                          "(--class)"));
    }
  }
  if (header.size() < 2) return header_where.Error(1, "need at least one attribute and a class");
  if (table.rows.empty()) return header_where.Error(1, "a header but no rows");
  const std::vector<std::vector<Field>>& rows = table.rows;
  const std::vector<std::size_t>& row_lines = table.lines;
  std::vector<std::size_t> columns;  // attribute columns in header order
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (c != class_col) columns.push_back(c);
  }
  Schema schema;
  if (like) {
    for (const Attribute& a : like->attributes()) {
      auto it = std::find_if(header.begin(), header.end(),
                             [&](const Field& f) { return f.text == a.name; });
      if (it == header.end() || static_cast<std::size_t>(it - header.begin()) == class_col) {
        return header_where.Error(1, absl::StrCat("no column for attribute '", a.name, "'"));
      }
    }
    columns.clear();
    for (const Attribute& a : like->attributes()) {
      columns.push_back(
          static_cast<std::size_t>(std::find_if(header.begin(), header.end(),
                                                [&](const Field& f) { return f.text == a.name; }) -
                                   header.begin()));
    }
    schema = *like;
  } else {
    OLDEX_RETURN_IF_ERROR(CheckDeclaredKinds(table, options.kinds, {class_col}));
    std::vector<Attribute> attributes;
    for (std::size_t c : columns) {
      OLDEX_ASSIGN_OR_RETURN(const bool numeric, IsNumericColumn(table, c, options.kinds));
      std::set<std::string> symbols;
      if (!numeric) {
        for (const auto& r : rows) {
          if (!IsMissingText(r[c].text)) symbols.insert(r[c].text);
        }
      }
      attributes.push_back(
          numeric ? Attribute::Numeric(header[c].text)
                  : Attribute::Symbolic(header[c].text, {symbols.begin(), symbols.end()}));
    }
    std::set<std::string> classes;
    for (const auto& r : rows) {
      if (!IsMissingText(r[class_col].text)) classes.insert(r[class_col].text);
    }
    schema = Schema(std::move(attributes), {classes.begin(), classes.end()});
    const absl::Status valid = schema.Validate();
    if (!valid.ok()) return header_where.Error(1, std::string(valid.message()));
  }
  Builder builder(std::move(schema), like != nullptr);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    std::vector<const Field*> values;
    for (std::size_t c : columns) values.push_back(&rows[r][c]);
    OLDEX_RETURN_IF_ERROR(builder.Add(values, rows[r][class_col], Where{&path, row_lines[r]}));
  }
  return std::move(builder).Finish();
}

// --- ARFF ----------------------------------------------------------------------------------------

absl::StatusOr<Dataset> ReadArff(const std::string& path, const ReadOptions& options,
                                 const Schema* like) {
  OLDEX_ASSIGN_OR_RETURN(std::vector<std::string> lines, ReadLines(path));
  std::vector<Attribute> columns;
  std::size_t data_at = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string text = StripComment(lines[i], '%');
    if (text.empty()) continue;
    const Where where{&path, i + 1};
    const std::string lower = util::ToLower(text);
    if (lower.starts_with("@relation")) continue;
    if (lower.starts_with("@data")) {
      data_at = i + 1;
      break;
    }
    if (!lower.starts_with("@attribute")) {
      return where.Error(1, "expected @relation, @attribute or @data");
    }
    std::string_view rest = util::Trim(std::string_view(text).substr(10));
    std::string name;
    if (!rest.empty() && (rest[0] == '\'' || rest[0] == '"')) {
      const std::size_t close = rest.find(rest[0], 1);
      if (close == std::string_view::npos) return where.Error(12, "unterminated quote");
      name = std::string(rest.substr(1, close - 1));
      rest = rest.substr(close + 1);
    } else {
      const std::size_t sp = rest.find_first_of(" \t");
      if (sp == std::string_view::npos) return where.Error(12, "attribute without a type");
      name = std::string(rest.substr(0, sp));
      rest = rest.substr(sp);
    }
    rest = util::Trim(rest);
    const std::string type = util::ToLower(rest);
    if (type == "numeric" || type == "real" || type == "integer") {
      columns.push_back(Attribute::Numeric(name));
    } else if (!rest.empty() && rest.front() == '{' && rest.back() == '}') {
      OLDEX_ASSIGN_OR_RETURN(std::vector<Field> fields,
                             SplitFields(rest.substr(1, rest.size() - 2), where));
      std::vector<std::string> symbols;
      for (Field& f : fields) symbols.push_back(std::move(f.text));
      columns.push_back(Attribute::Symbolic(name, std::move(symbols)));
    } else {
      return where.Error(1, absl::StrCat("unsupported attribute type '", std::string(rest), "'"));
    }
  }
  if (columns.empty()) {
    return absl::InvalidArgumentError(path + (data_at == lines.size()
                                                  ? ": no @attribute or @data section"
                                                  : ": @data comes before any @attribute"));
  }
  std::size_t class_col = columns.size() - 1;
  if (!options.class_column.empty()) {
    auto it = std::find_if(columns.begin(), columns.end(),
                           [&](const Attribute& a) { return a.name == options.class_column; });
    if (it == columns.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": no attribute named '", options.class_column, "'"));
    }
    class_col = static_cast<std::size_t>(it - columns.begin());
  }
  if (columns[class_col].kind != AttributeKind::kSymbolic) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": the class attribute '", columns[class_col].name, "' must be nominal ({a,b,...})"));
  }
  std::vector<Attribute> attributes;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c != class_col) attributes.push_back(columns[c]);
  }
  Schema schema(std::move(attributes), columns[class_col].symbols);
  const absl::Status valid = schema.Validate();
  if (!valid.ok()) return absl::InvalidArgumentError(absl::StrCat(path, ": ", valid.message()));
  if (like && like->attributes() != schema.attributes()) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": its attributes do not match the training data's"));
  }
  Builder builder(like ? *like : std::move(schema), like != nullptr);
  OLDEX_RETURN_IF_ERROR(ForEachRow(
      lines, data_at, columns.size(), path,
      [](const std::string& l) { return StripComment(l, '%'); },
      [&](const std::vector<Field>& fields, const Where& where) {
        std::vector<const Field*> values;
        for (std::size_t c = 0; c < fields.size(); ++c) {
          if (c != class_col) values.push_back(&fields[c]);
        }
        return builder.Add(values, fields[class_col], where);
      }));
  return std::move(builder).Finish();
}

}  // namespace

bool IsMissingText(std::string_view s) { return s.empty() || s == "?"; }

std::optional<double> ParseNumber(std::string_view s) {
  // std::from_chars takes no '+'; one before a digit or a point is the number's sign.
  if (s.size() > 1 && s[0] == '+' &&
      (std::isdigit(static_cast<unsigned char>(s[1])) || s[1] == '.')) {
    s.remove_prefix(1);
  }
  double v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc() || p != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

absl::Status CsvTable::Error(std::size_t row, const CsvCell& cell, const std::string& what) const {
  return Where{&path, lines[row]}.Error(cell.column, what);
}

std::optional<std::size_t> CsvTable::Column(std::string_view name) const {
  for (std::size_t c = 0; c < header.size(); ++c) {
    if (header[c].text == name) return c;
  }
  return std::nullopt;
}

namespace {

// CsvTableOf cuts the lines of `path` into a table.
absl::StatusOr<CsvTable> CsvTableOf(const std::vector<std::string>& lines,
                                    const std::string& path) {
  CsvTable table;
  table.path = path;
  std::size_t header_at = 0;
  while (header_at < lines.size() && util::Trim(lines[header_at]).empty()) ++header_at;
  if (header_at == lines.size()) return absl::InvalidArgumentError(path + ": the file is empty");
  table.header_line = header_at + 1;
  const Where header_where{&path, table.header_line};
  OLDEX_ASSIGN_OR_RETURN(table.header, SplitFields(lines[header_at], header_where));
  std::map<std::string_view, std::size_t> columns;  // a wide stream has 64,000 of them
  for (std::size_t c = 0; c < table.header.size(); ++c) {
    const Field& f = table.header[c];
    if (f.text.empty()) {
      return header_where.Error(f.column, absl::StrCat("column ", c + 1, " has no name"));
    }
    if (const auto [it, added] = columns.emplace(f.text, c + 1); !added) {
      return header_where.Error(
          f.column, absl::StrCat("column name '", f.text, "' is also column ", it->second, "'s"));
    }
  }
  OLDEX_RETURN_IF_ERROR(ForEachRow(
      lines, header_at + 1, table.header.size(), path,
      [](const std::string& l) { return std::string(util::Trim(l)); },
      [&](const std::vector<Field>& fields, const Where& where) {
        table.rows.push_back(fields);
        table.lines.push_back(where.line);
        return absl::OkStatus();
      }));
  return table;
}

}  // namespace

absl::StatusOr<CsvTable> ReadCsvTable(const std::string& path) {
  OLDEX_ASSIGN_OR_RETURN(std::vector<std::string> lines, ReadLines(path));
  return CsvTableOf(lines, path);
}

absl::StatusOr<CsvTable> ParseCsvTable(std::string_view text, const std::string& name) {
  std::vector<std::string> lines = SplitLines(text);
  OLDEX_RETURN_IF_ERROR(CheckText(lines, name));
  return CsvTableOf(lines, name);
}

namespace {

bool Declared(const std::vector<std::string>& names, std::string_view name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

}  // namespace

absl::Status CheckDeclaredKinds(const CsvTable& table, const DeclaredKinds& kinds,
                                const std::vector<std::size_t>& not_attributes) {
  const Where header{&table.path, table.header_line};
  for (const auto* names : {&kinds.numeric, &kinds.symbolic}) {
    for (const std::string& name : *names) {
      const std::optional<std::size_t> c = table.Column(name);
      if (!c) {
        return header.Error(1, absl::StrCat("no column named '", name, "' (its kind is declared)"));
      }
      if (std::find(not_attributes.begin(), not_attributes.end(), *c) != not_attributes.end()) {
        return header.Error(
            table.header[*c].column,
            absl::StrCat("'", name, "' is not an attribute; only attributes have kinds"));
      }
    }
  }
  for (const std::string& name : kinds.numeric) {
    if (Declared(kinds.symbolic, name)) {
      return header.Error(table.header[*table.Column(name)].column,
                          absl::StrCat("'", name, "' is declared both numeric and symbolic"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<double> NumberAt(const CsvTable& table, std::size_t row, std::size_t column) {
  const CsvCell& cell = table.rows[row][column];
  if (const std::optional<double> v = ParseNumber(cell.text)) return *v;
  return table.Error(row, cell,
                     absl::StrCat("expected a number for '", table.header[column].text, "', got '",
                                  cell.text, "'"));
}

absl::StatusOr<bool> IsNumericColumn(const CsvTable& table, std::size_t column,
                                     const DeclaredKinds& kinds) {
  const std::string& name = table.header[column].text;
  if (Declared(kinds.symbolic, name)) return false;
  const bool declared_numeric = Declared(kinds.numeric, name);
  // The first present number and the first present non-number, as rows.
  std::optional<std::size_t> first_number, first_text;
  std::size_t numbers = 0, texts = 0;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const std::string& t = table.rows[r][column].text;
    if (IsMissingText(t)) continue;
    if (ParseNumber(t)) {
      ++numbers;
      if (!first_number) first_number = r;
    } else {
      if (declared_numeric) return NumberAt(table, r, column).status();
      ++texts;
      if (!first_text) first_text = r;
    }
  }
  if (declared_numeric || texts == 0) return true;
  if (numbers == 0) return false;
  // Both kinds: name the first value of the rarer kind (on a tie, the first text).
  const bool stray_is_text = texts <= numbers;
  const std::size_t r = stray_is_text ? *first_text : *first_number;
  const std::size_t other = stray_is_text ? *first_number : *first_text;
  return table.Error(
      r, table.rows[r][column],
      absl::StrCat(
          "column '", name, "' has ", numbers, " numbers and ", texts, " other values (",
          stray_is_text ? "this is the first non-number, '" : "this is the first number, '",
          table.rows[r][column].text, "'; line ", table.lines[other], " has '",
          table.rows[other][column].text,
          "'): fix the value, or declare the column's kind (numeric or symbolic)"));
}

absl::StatusOr<Dataset> ReadDataset(const std::string& path, const ReadOptions& options,
                                    const Schema* like) {
  const std::string ext = util::ToLower(std::filesystem::path(path).extension().string());
  if (ext == ".csv") return ReadCsv(path, options, like);
  if (!options.kinds.numeric.empty() || !options.kinds.symbolic.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": declared column kinds are for CSV; this format states every attribute's kind"));
  }
  if (ext == ".arff") return ReadArff(path, options, like);
  if (ext == ".data" || ext == ".test") return ReadC45(path, options, like);
  return absl::InvalidArgumentError(absl::StrCat(path, ": unknown data format '", ext,
                                                 "' (expected .csv, .data, .test or .arff)"));
}

}  // namespace oldex::dataset
