#pragma once
// Strict reading of JSON input files. Every accessor checks type, shape and finiteness and, on
// failure, throws InputError "<file>: key '<path>': expected <what>, got <what was there>".
// Fields are addressed by a dotted path ("weights.Q_e") so nested errors still say where they are.
#include <Eigen/Dense>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace empc {

class JsonReader {
 public:
  // Parses the file; a syntax error names the file and the byte where parsing stopped.
  static JsonReader from_file(const std::filesystem::path& path);
  // For JSON already in memory; `source` is what error messages call it.
  JsonReader(nlohmann::json doc, std::string source);

  const nlohmann::json& doc() const { return doc_; }
  const std::string& source() const { return source_; }

  bool has(const std::string& key) const;
  // A sub-object as its own reader: errors inside it carry the full dotted path.
  JsonReader object(const std::string& key) const;
  std::vector<JsonReader> array_of_objects(const std::string& key) const;

  double number(const std::string& key) const;
  double number_in(const std::string& key, double lo, double hi) const;
  int integer(const std::string& key) const;
  bool boolean(const std::string& key) const;
  std::string string(const std::string& key) const;
  std::string string_or(const std::string& key, const std::string& fallback) const;

  // Matrices are lists of rows. rows/cols < 0 accept any size (but rows must be equal length).
  Eigen::MatrixXd matrix(const std::string& key, int rows = -1, int cols = -1) const;
  // A list of numbers (also accepts an n x 1 or 1 x n list of rows).
  Eigen::VectorXd vector(const std::string& key, int size = -1) const;

  [[noreturn]] void fail(const std::string& key, const std::string& expected,
                         const std::string& got = "") const;

 private:
  const nlohmann::json& at(const std::string& key) const;
  std::string path(const std::string& key) const;

  nlohmann::json doc_;
  std::string source_;
  std::string prefix_;
};

// Writers that mirror the reader: matrices as lists of rows.
nlohmann::json to_json(const Eigen::MatrixXd& m);
nlohmann::json to_json_vector(const Eigen::VectorXd& v);

}  // namespace empc
