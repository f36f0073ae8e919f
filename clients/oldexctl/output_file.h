// output_file.h — where a command writes its data: a file, or stdout for "-".
//
//   OutputFile out(args.out);      // throws a UsageError if the file cannot be opened
//   out.stream() << ...;
//   out.Finish();                  // throws a UsageError if anything failed to be written
#pragma once

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "clients/oldexctl/command_error.h"

namespace oldex::oldexctl {

class OutputFile {
 public:
  explicit OutputFile(std::string path) : path_(std::move(path)) {
    if (path_ == "-") return;
    file_.open(path_, std::ios::trunc);
    if (!file_) throw UsageError("cannot write " + path_ + ": " + std::strerror(errno));
  }
  std::ostream& stream() { return path_ == "-" ? std::cout : file_; }
  void Finish() {
    if (!stream().flush()) throw UsageError("cannot write " + path_);
  }

 private:
  std::string path_;
  std::ofstream file_;
};

}  // namespace oldex::oldexctl
