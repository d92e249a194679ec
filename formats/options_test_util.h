// Round-trip checks every options struct's test runs (tests only).
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "formats/config.h"
#include "formats/options.h"

namespace bingrasp {

// Defaults pass Check; write -> read -> write gives identical text; the help lists keys.
// `read` parses a written section (FromConfig, or a loader for structs without one).
template <typename T>
void ExpectOptionsRoundTrip(const T& options, const std::function<T(const ConfigMap&)>& read) {
  EXPECT_NO_THROW(options.Check());
  ConfigWriter first;
  options.Write(&first);
  const T back = read(ConfigMap::LoadString(first.Text(), "written.yaml"));
  EXPECT_NO_THROW(back.Check());
  ConfigWriter second;
  back.Write(&second);
  EXPECT_EQ(second.Text(), first.Text());
  EXPECT_FALSE(OptionsHelp<T>().empty());
}

template <typename T>
void ExpectOptionsRoundTrip(const T& options = T()) {
  ExpectOptionsRoundTrip<T>(options, [](const ConfigMap& c) { return T::FromConfig(c); });
}

}  // namespace bingrasp
