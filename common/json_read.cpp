#include "common/json_read.hpp"

#include <cmath>

#include "common/atomic_file.hpp"
#include "common/error.hpp"

namespace empc {

namespace {

std::string describe(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return std::string(j.type_name()) + " " + s;
}

}  // namespace

JsonReader JsonReader::from_file(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  try {
    return JsonReader(nlohmann::json::parse(text), path.string());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path.string() + ": not valid JSON (byte " + std::to_string(e.byte) +
                     "): " + e.what());
  }
}

JsonReader::JsonReader(nlohmann::json doc, std::string source)
    : doc_(std::move(doc)), source_(std::move(source)) {
  if (!doc_.is_object()) throw InputError(source_ + ": expected a JSON object at the top level");
}

std::string JsonReader::path(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void JsonReader::fail(const std::string& key, const std::string& expected,
                      const std::string& got) const {
  std::string msg = source_ + ": key '" + path(key) + "': expected " + expected;
  if (!got.empty()) msg += ", got " + got;
  throw InputError(msg);
}

bool JsonReader::has(const std::string& key) const {
  return doc_.contains(key);
}

const nlohmann::json& JsonReader::at(const std::string& key) const {
  auto it = doc_.find(key);
  if (it == doc_.end()) fail(key, "a value", "nothing (the key is missing)");
  return *it;
}

JsonReader JsonReader::object(const std::string& key) const {
  const auto& j = at(key);
  if (!j.is_object()) fail(key, "an object", describe(j));
  JsonReader sub(j, source_);
  sub.prefix_ = path(key);
  return sub;
}

std::vector<JsonReader> JsonReader::array_of_objects(const std::string& key) const {
  const auto& j = at(key);
  if (!j.is_array()) fail(key, "a list of objects", describe(j));
  std::vector<JsonReader> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    if (!j[i].is_object()) fail(item, "an object", describe(j[i]));
    JsonReader sub(j[i], source_);
    sub.prefix_ = path(item);
    out.push_back(std::move(sub));
  }
  return out;
}

double JsonReader::number(const std::string& key) const {
  const auto& j = at(key);
  if (!j.is_number()) fail(key, "a finite number", describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(key, "a finite number", describe(j));
  return v;
}

double JsonReader::number_in(const std::string& key, double lo, double hi) const {
  const double v = number(key);
  if (v < lo || v > hi)
    fail(key, "a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
         std::to_string(v));
  return v;
}

int JsonReader::integer(const std::string& key) const {
  const auto& j = at(key);
  if (!j.is_number_integer()) fail(key, "an integer", describe(j));
  return j.get<int>();
}

bool JsonReader::boolean(const std::string& key) const {
  const auto& j = at(key);
  if (!j.is_boolean()) fail(key, "true or false", describe(j));
  return j.get<bool>();
}

std::string JsonReader::string(const std::string& key) const {
  const auto& j = at(key);
  if (!j.is_string()) fail(key, "a string", describe(j));
  return j.get<std::string>();
}

std::string JsonReader::string_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

Eigen::MatrixXd JsonReader::matrix(const std::string& key, int rows, int cols) const {
  const auto& j = at(key);
  const std::string shape = (rows >= 0 ? std::to_string(rows) : std::string("n")) + " x " +
                            (cols >= 0 ? std::to_string(cols) : std::string("m"));
  const std::string expected = "a " + shape + " matrix as a list of rows of finite numbers";
  if (!j.is_array()) fail(key, expected, describe(j));
  const int r = static_cast<int>(j.size());
  if (rows >= 0 && r != rows) fail(key, expected, std::to_string(r) + " rows");
  int c = cols;
  if (r > 0) {
    if (!j[0].is_array()) fail(key, expected, "row 0 is " + describe(j[0]));
    if (c < 0) c = static_cast<int>(j[0].size());
  }
  if (c < 0) c = 0;
  Eigen::MatrixXd m(r, c);
  for (int i = 0; i < r; ++i) {
    const auto& row = j[i];
    if (!row.is_array() || static_cast<int>(row.size()) != c)
      fail(key, expected, "row " + std::to_string(i) + " is " + describe(row));
    for (int k = 0; k < c; ++k) {
      const auto& v = row[k];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        fail(key, expected,
             "entry (" + std::to_string(i) + ", " + std::to_string(k) + ") is " + describe(v));
      m(i, k) = v.get<double>();
    }
  }
  return m;
}

Eigen::VectorXd JsonReader::vector(const std::string& key, int size) const {
  const auto& j = at(key);
  const std::string expected =
      "a list of " + (size >= 0 ? std::to_string(size) + " " : std::string()) + "finite numbers";
  if (!j.is_array()) fail(key, expected, describe(j));
  // Accept a column or row written as a list of rows, as matrix writers often produce.
  if (!j.empty() && j[0].is_array()) {
    Eigen::MatrixXd m = matrix(key);
    if (m.cols() != 1 && m.rows() != 1) fail(key, expected, "a matrix");
    Eigen::VectorXd v = m.reshaped();
    if (size >= 0 && v.size() != size) fail(key, expected, std::to_string(v.size()) + " numbers");
    return v;
  }
  const int n = static_cast<int>(j.size());
  if (size >= 0 && n != size) fail(key, expected, std::to_string(n) + " numbers");
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) {
    if (!j[i].is_number() || !std::isfinite(j[i].get<double>()))
      fail(key, expected, "entry " + std::to_string(i) + " is " + describe(j[i]));
    v(i) = j[i].get<double>();
  }
  return v;
}

nlohmann::json to_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    rows.push_back(std::move(row));
  }
  return rows;
}

nlohmann::json to_json_vector(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

}  // namespace empc
