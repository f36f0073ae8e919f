// dataset.h — reading labelled data files into an ITI schema and instances.
//
//   absl::StatusOr<Dataset> train = ReadDataset("pima.data", {});        // C4.5, ./names
//   absl::StatusOr<Dataset> test  = ReadDataset("pima.test", {}, &train->schema);
//
// The format follows the extension:
//   .data / .test  C4.5: a `names` file (ReadOptions::names_path, default `names` beside the
//                  data, or STEM.names) lists classes and attributes; rows `v1,...,vA,class.`
//                  (final period optional), `?` missing, `|` starts a comment.
//   .csv           a header row; the class column is ReadOptions::class_column (default: the
//                  last; for a file read `like` a training schema, the one column that is not a
//                  training attribute, if there is exactly one); empty or `?` is missing.  A
//                  column's kind (ColumnKind below) is what its values say: numeric when every
//                  present value is a number, symbolic when none is; a column with both is an
//                  error naming the first value of the rarer kind, unless its kind is declared
//                  (ReadOptions::kinds) — a stray token never changes a column's meaning.
//                  A header without rows is an error.  Classes and symbols are sorted by name,
//                  so the schema does not depend on row order.
//   .arff          Weka's ARFF: @attribute NAME numeric|real|integer|{a,b}; @data; `%` comments;
//                  the class is the last attribute unless class_column names another.
// Errors are INVALID_ARGUMENT (NOT_FOUND for a missing file) and say file:line:column.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "common/iti/schema.h"

namespace oldex::dataset {

struct Dataset {
  iti::Schema schema;
  std::vector<iti::Instance> instances;
  std::vector<std::size_t> lines;  // the 1-based source line of each instance
};

// DeclaredKinds: CSV columns whose kind the user states instead of letting the values say it.
// A numeric column's non-numbers are errors; a symbolic column's numbers are symbols.
struct DeclaredKinds {
  std::vector<std::string> numeric;
  std::vector<std::string> symbolic;
};

struct ReadOptions {
  std::string class_column;  // CSV/ARFF: the class column's name; empty = the last column
  std::string names_path;    // C4.5: the names file; empty = default (see above)
  // CSV training data only (a test file takes the training schema; C4.5 and ARFF state their
  // kinds themselves, so declaring any for them is an error).
  DeclaredKinds kinds;
};

// CsvCell is one comma-separated value and its 1-based column.
struct CsvCell {
  std::string text;
  std::size_t column = 0;
};

// CsvTable is a CSV file cut into cells: its header and its rows (every row as wide as the
// header; blank lines skipped), with each row's 1-based line for error messages.
struct CsvTable {
  std::string path;
  std::vector<CsvCell> header;
  std::size_t header_line = 0;
  std::vector<std::vector<CsvCell>> rows;
  std::vector<std::size_t> lines;

  // Error is INVALID_ARGUMENT "path:line:column: what" for a cell of row `row`.
  absl::Status Error(std::size_t row, const CsvCell& cell, const std::string& what) const;
  // Column returns the index of the header cell named `name`.
  std::optional<std::size_t> Column(std::string_view name) const;
};

// ReadCsvTable reads a CSV file with a header row.  Quotes ('…' or "…") group a value.
absl::StatusOr<CsvTable> ReadCsvTable(const std::string& path);
// ParseCsvTable: the same for CSV text held in memory; `name` stands for the path in errors.
absl::StatusOr<CsvTable> ParseCsvTable(std::string_view text, const std::string& name);

// CheckDeclaredKinds: INVALID_ARGUMENT naming the header if a declared column is not in the
// table, is declared both numeric and symbolic, or is one of `not_attributes` (the class
// column, an iteration column: they have no kind to declare).
absl::Status CheckDeclaredKinds(const CsvTable& table, const DeclaredKinds& kinds,
                                const std::vector<std::size_t>& not_attributes);

// IsNumericColumn decides column `column`'s kind by the rule above: true for numeric, false for
// symbolic, INVALID_ARGUMENT "path:line:column: …" for a declared-numeric column's non-number
// or an undeclared column that mixes numbers and text.
absl::StatusOr<bool> IsNumericColumn(const CsvTable& table, std::size_t column,
                                     const DeclaredKinds& kinds);

// NumberAt parses the cell of row `row` in column `column` as a number (the caller has checked
// that it is not missing); INVALID_ARGUMENT "path:line:column: expected a number for 'NAME',
// got 'TEXT'" otherwise.
absl::StatusOr<double> NumberAt(const CsvTable& table, std::size_t row, std::size_t column);

// IsMissingText: empty or "?" marks a missing value.
bool IsMissingText(std::string_view s);
// ParseNumber parses a whole cell as a finite number.
std::optional<double> ParseNumber(std::string_view s);

// ReadDataset reads `path`.  With `like` (the training schema) the file must have the same
// attributes (by name for CSV/ARFF, by position for C4.5); classes and symbols the training data
// did not have are appended to the returned schema's lists.
absl::StatusOr<Dataset> ReadDataset(const std::string& path, const ReadOptions& options,
                                    const iti::Schema* like = nullptr);

}  // namespace oldex::dataset
