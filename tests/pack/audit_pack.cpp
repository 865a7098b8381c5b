// pack_audit PACK.s3d [--translation-only]: judges a saved pack with the same independent checks
// as the pack tests (tests/pack/pack_checks.h: reference checker, exact predicates, no engine
// bookkeeping). For studies too long for the test suite (bench/, docs/performance.md): the silt
// model, the sphere check. Exit 0 when every check holds, 1 when one fails, 2 on bad arguments.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "settle3d/pack_file.h"
#include "tests/pack/pack_checks.h"

namespace {

std::string g_pack_path;
bool g_translation_only = false;

TEST(PackAudit, SavedPack) {
  const s3d::Pack pack = s3d::read_pack_file(g_pack_path);
  std::printf("%s: %zu grains, %llu forced stops\n", g_pack_path.c_str(), pack.grains.size(),
              static_cast<unsigned long long>(pack.stats.forced_stops));
  EXPECT_EQ(pack.stats.forced_stops, 0u);
  s3d::test::expect_no_interpenetration(pack);
  if (g_translation_only)
    s3d::test::expect_every_grain_touches_something(pack);
  else
    s3d::test::expect_every_grain_stable(pack);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--translation-only")
      g_translation_only = true;
    else if (g_pack_path.empty() && a.rfind("--", 0) != 0)
      g_pack_path = a;
    else {
      std::fprintf(stderr, "pack_audit: unexpected argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (g_pack_path.empty()) {
    std::fprintf(stderr, "usage: pack_audit PACK.s3d [--translation-only]\n");
    return 2;
  }
  return RUN_ALL_TESTS() == 0 ? 0 : 1;
}
