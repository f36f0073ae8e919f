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
//                  training attribute, if there is exactly one); empty or `?` is missing; a column
//                  is numeric when every present value is a number, else symbolic.  Classes and
//                  symbols are sorted by name, so the schema does not depend on row order.
//   .arff          Weka's ARFF: @attribute NAME numeric|real|integer|{a,b}; @data; `%` comments;
//                  the class is the last attribute unless class_column names another.
// Errors are INVALID_ARGUMENT (NOT_FOUND for a missing file) and say file:line:column.
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "common/iti/schema.h"

namespace oldex::dataset {

struct Dataset {
  iti::Schema schema;
  std::vector<iti::Instance> instances;
  std::vector<std::size_t> lines;  // the 1-based source line of each instance
};

struct ReadOptions {
  std::string class_column;  // CSV/ARFF: the class column's name; empty = the last column
  std::string names_path;    // C4.5: the names file; empty = default (see above)
};

// ReadDataset reads `path`.  With `like` (the training schema) the file must have the same
// attributes (by name for CSV/ARFF, by position for C4.5); classes and symbols the training data
// did not have are appended to the returned schema's lists.
absl::StatusOr<Dataset> ReadDataset(const std::string& path, const ReadOptions& options,
                                    const iti::Schema* like = nullptr);

}  // namespace oldex::dataset
