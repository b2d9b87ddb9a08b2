// Minimal command-line parsing shared by the vloc tools: --flag VALUE pairs and
// boolean --switches, with errors that name the flag.
#ifndef VLOC_TOOLING_ARGS_H_
#define VLOC_TOOLING_ARGS_H_

#include <map>
#include <set>
#include <string>
#include <vector>

namespace vloc {

class Args {
 public:
  // `valued` lists flags that take a value, `switches` those that do not.
  Args(int argc, char** argv, int first, const std::set<std::string>& valued,
       const std::set<std::string>& switches);
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  bool Has(const std::string& flag) const;
  std::string Get(const std::string& flag, const std::string& fallback = "") const;
  // Parses an unsigned integer / double / "x,y,z"; sets error() on bad input.
  unsigned long GetUint(const std::string& flag, unsigned long fallback);
  double GetDouble(const std::string& flag, double fallback);
  bool GetVec3(const std::string& flag, double out[3]);
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> switches_set_;
  std::vector<std::string> positional_;
  std::string error_;
};

}  // namespace vloc

#endif  // VLOC_TOOLING_ARGS_H_
