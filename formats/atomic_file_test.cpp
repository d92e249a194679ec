// Output folders written whole: a dead run's staging folder is removed by the next run, a live
// run's is kept, and committing replaces an existing folder without leaving anything beside it.
#include "formats/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "formats/dataset_lock.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(StagingFolder, DeadRunsAreRemovedLiveOnesKeptAndCommitReplacesTheOldFolder) {
  const fs::path root =
      fs::temp_directory_path() / ("bingrasp_staging_" + std::to_string(getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  const std::string target = (root / "out").string();
  ASSERT_NE(::kill(2147483646, 0), 0);
  const fs::path dead = root / ("out.tmp-2147483646-0@" + HostName());
  const fs::path dead_other = root / ("other.tmp-2147483646-0@" + HostName());
  const fs::path live = root / ("out.tmp-" + std::to_string(getppid()) + "-0@" + HostName());
  for (const fs::path& p : {dead, dead_other, live}) {
    fs::create_directories(p);
    std::ofstream(p / "part.txt") << "x";
  }
  std::vector<std::string> removed;
  const std::string staging = CreateStagingFolder(target, &removed);
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_EQ(fs::path(removed[0]).filename(), dead.filename());
  EXPECT_TRUE(fs::exists(dead_other)) << "another target's staging folder is not ours";
  EXPECT_TRUE(fs::exists(live)) << "a live run's staging folder stays";
  EXPECT_TRUE(fs::is_directory(staging) && fs::is_empty(staging));
  fs::remove_all(dead_other);
  fs::remove_all(live);

  std::ofstream(fs::path(staging) / "new.txt") << "new";
  CommitStagingFolder(staging, target);
  EXPECT_EQ(Names(root), std::vector<std::string>{"out"});
  EXPECT_EQ(Names(target), std::vector<std::string>{"new.txt"});

  // A second commit replaces the folder whole: the old file is gone, nothing is left beside.
  const std::string again = CreateStagingFolder(target);
  std::ofstream(fs::path(again) / "newer.txt") << "newer";
  CommitStagingFolder(again, target);
  EXPECT_EQ(Names(root), std::vector<std::string>{"out"});
  EXPECT_EQ(Names(target), std::vector<std::string>{"newer.txt"});
  fs::remove_all(root);
}

}  // namespace
}  // namespace bingrasp
