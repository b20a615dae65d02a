// Sorts and reduces with the host backend; exits 0 when the results are right.
#include <disc/disc.hpp>

#include <cstdio>
#include <vector>

int main() {
  std::vector<int> keys = {3, 1, 2, 1, 3, 3};
  std::vector<int> values = {1, 1, 1, 1, 1, 1};
  disc::sort_by_key(disc::host{}, keys, values);
  std::vector<int> unique_keys(keys.size()), counts(keys.size());
  auto n = disc::reduce_by_key(disc::host{}, keys, values, unique_keys, counts);
  bool ok = n == 3 && counts[0] == 2 && counts[1] == 1 && counts[2] == 3;
  std::printf("consumer: %s\n", ok ? "ok" : "wrong");
  return ok ? 0 : 1;
}
