// A name -> entry registry for the families users extend (sensor profiles, labelers,
// gripper types): the built-in entries of a fixed table, in its order, then those registered
// since (a plug-in's or a test's static registration line). `Info` has a `name` field.
// Keep one as a function-local static, so that registrations from other files find it
// constructed whatever the order of static initialisation.
#pragma once

#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "formats/error.h"

namespace bingrasp {

template <typename Info>
class NamedRegistry {
 public:
  // `family` names an entry in errors, e.g. "sensor profile".
  NamedRegistry(std::string family, std::vector<Info> builtin)
      : family_(std::move(family)), builtin_(std::move(builtin)) {}

  std::vector<Info> All() const {
    std::vector<Info> all = builtin_;
    std::lock_guard<std::mutex> lock(mutex_);
    all.insert(all.end(), registered_.begin(), registered_.end());
    return all;
  }
  std::vector<std::string> Names() const {
    std::vector<std::string> names;
    for (const Info& info : All()) names.push_back(info.name);
    return names;
  }
  std::optional<Info> Find(const std::string& name) const {
    for (const Info& info : All()) {
      if (info.name == name) return info;
    }
    return std::nullopt;
  }
  // Throws WorkError if the name is taken.
  void Add(const Info& info) {
    if (Find(info.name)) throw WorkError(family_ + " '" + info.name + "' is registered twice");
    std::lock_guard<std::mutex> lock(mutex_);
    registered_.push_back(info);
  }

 private:
  std::string family_;
  std::vector<Info> builtin_;
  mutable std::mutex mutex_;
  std::vector<Info> registered_;
};

}  // namespace bingrasp
