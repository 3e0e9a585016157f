// libFuzzer target: scenario configuration (scenarios/common/config.cpp). The input is a TOML
// file merged as a layer that defines keys; every key is then read through each typed getter
// (as scenarios and params.cpp read materials and interactions), and the last line of the input
// is also tried as a --set override. Every refusal must be an InputError naming its source.
#include <sstream>

#include "config.h"
#include "fuzz_common.h"

namespace {

void read_every_key(seedsim::scenario::Config& c) {
  std::istringstream lines(c.canonical());
  std::string line;
  while (std::getline(lines, line)) {
    const std::string key = line.substr(0, line.find(" = "));
    if (!c.has(key)) continue;  // a quoted key holding " = " or a line break
    const auto quietly = [](auto&& f) {
      try {
        f();
        return true;
      } catch (const seedsim::InputError&) {
        return false;
      }
    };
    // The getter of the value's kind (as a scenario reads it) and the ranged ones on numbers;
    // one wrong-kind read per key, so the target stays fast (exceptions are slow under ASan).
    if (quietly([&] { (void)c.number(key); })) {
      quietly([&] { (void)c.positive(key); });
      quietly([&] { (void)c.number(key, -1.0, 0.5, true, true); });  // a Poisson ratio
      quietly([&] { (void)c.number(key, 0.0, 1.0, true, false); });  // a restitution
      quietly([&] { (void)c.integer(key, 0, 1000); });
    } else if (quietly([&] { (void)c.string(key); })) {
      quietly([&] { (void)c.choice(key, {"eepa", "hertz_mindlin"}); });
    } else if (!quietly([&] { (void)c.numbers(key); })) {
      if (!quietly([&] { (void)c.strings(key); })) quietly([&] { (void)c.boolean(key); });
    }
    (void)c.where(key);
  }
  (void)c.keys_under("materials");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = seedsim::fuzz::as_file(data, size, ".toml");
  const std::string text(reinterpret_cast<const char*>(data), size);
  seedsim::fuzz::expect_only_input_errors([&] {
    seedsim::scenario::Config c;
    c.merge_file(path, true);
    const auto nl = text.rfind('\n', text.size() > 1 ? text.size() - 2 : 0);
    const std::string last = nl == std::string::npos ? text : text.substr(nl + 1);
    try {
      c.set_override(last.substr(0, last.find('\n')));
    } catch (const seedsim::InputError&) {
    }
    read_every_key(c);
    // A second layer that may only change keys of the first: the same file again.
    c.merge_file(path, false);
    c.finish();
  });
  return 0;
}
