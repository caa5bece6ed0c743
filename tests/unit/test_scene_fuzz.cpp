// A bounded mutation fuzzer of scene parsing and admission (issue 11): a
// fixed number of mutations with a fixed seed, in a few seconds, so every
// run of the suite tries the same inputs and a failure always reproduces.
// The coverage-guided libFuzzer target (tests/fuzz/fuzz_scene.cpp,
// deploy/run-fuzz.sh) explores further; this one runs in every suite run.
//
// Seeds: tests/fuzz/corpus/*.json (the example scenes and a few edge
// cases). Each iteration mutates one seed either as text (bytes flipped,
// cut, repeated, numbers replaced) or as a message (protobuf reflection:
// a field set to an extreme value, cleared, or a repeated field grown),
// then runs admission. The properties checked are the libFuzzer target's
// (tests/fuzz/scene_admission_check.hpp says which): nothing may crash or
// throw anything but SceneFormatError from the parser, and an accepted
// scene must be within every cap and round-trip through its canonical JSON.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/scene_admission_check.hpp"
#include "io/scene_codec.hpp"

namespace sonodem {
namespace {

namespace pb = google::protobuf;

constexpr int kIterations = 10000;
constexpr std::uint64_t kSeed = 20261217;

std::vector<std::string> corpus() {
  std::vector<std::string> seeds;
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(SONODEM_FUZZ_CORPUS_DIR)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());  // directory order is not fixed; the run must be
  for (const auto& f : files) {
    std::ifstream in(f);
    std::stringstream text;
    text << in.rdbuf();
    seeds.push_back(text.str());
  }
  return seeds;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : random_(seed) {}

  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(random_() % n); }
  bool coin() { return below(2) == 0; }

  std::string mutate_text(std::string s) {
    const int edits = 1 + static_cast<int>(below(4));
    static const char* const kTokens[] = {"2147483647", "-2147483648", "1e308", "-1e308", "0", "-1",
                                          "1e-320", "\"\"", "[]", "{}", "null", "\"a/b\"", "99999999999999999999"};
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t at = below(s.size());
      switch (below(4)) {
        case 0: s[at] = static_cast<char>(random_() & 0xff); break;
        case 1: s.erase(at, below(16) + 1); break;
        case 2: s.insert(at, s.substr(at, below(32) + 1)); break;
        default: {
          // Replace a number (a digit run) with an extreme token.
          std::size_t begin = at;
          while (begin < s.size() && !std::isdigit(static_cast<unsigned char>(s[begin]))) ++begin;
          std::size_t end = begin;
          while (end < s.size() && (std::isdigit(static_cast<unsigned char>(s[end])) || s[end] == '.' ||
                                    s[end] == 'e' || s[end] == '-')) {
            ++end;
          }
          if (begin < s.size()) s.replace(begin, end - begin, kTokens[below(std::size(kTokens))]);
        }
      }
    }
    return s;
  }

  void mutate_message(pb::Message& root) {
    const int edits = 1 + static_cast<int>(below(3));
    for (int e = 0; e < edits; ++e) mutate_somewhere(root, 0);
  }

 private:
  void mutate_somewhere(pb::Message& m, int depth) {
    const pb::Descriptor* d = m.GetDescriptor();
    if (d->field_count() == 0) return;
    const pb::FieldDescriptor* f = d->field(static_cast<int>(below(static_cast<std::size_t>(d->field_count()))));
    const pb::Reflection* r = m.GetReflection();
    if (f->is_repeated()) {
      mutate_repeated(m, f, depth);
      return;
    }
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (below(5) == 0) {
        r->ClearField(&m, f);
      } else if (depth < 6) {
        mutate_somewhere(*r->MutableMessage(&m, f), depth + 1);
      }
      return;
    }
    if (below(8) == 0) {
      r->ClearField(&m, f);
      return;
    }
    set_scalar(m, f, -1);
  }

  void mutate_repeated(pb::Message& m, const pb::FieldDescriptor* f, int depth) {
    const pb::Reflection* r = m.GetReflection();
    const int size = r->FieldSize(m, f);
    switch (below(4)) {
      case 0: r->ClearField(&m, f); return;
      case 1: {
        // Grow, sometimes past a cap (the caps are 16 to 1e5).
        const int add = coin() ? static_cast<int>(below(4)) + 1 : static_cast<int>(below(1200)) + 1;
        for (int i = 0; i < add; ++i) add_element(m, f, size > 0 ? static_cast<int>(below(size)) : -1);
        return;
      }
      default:
        if (size == 0) {
          add_element(m, f, -1);
        } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
          if (depth < 6) mutate_somewhere(*r->MutableRepeatedMessage(&m, f, static_cast<int>(below(size))), depth + 1);
        } else {
          set_scalar(m, f, static_cast<int>(below(size)));
        }
    }
  }

  // Appends a copy of element `like` (or a fresh one) to a repeated field.
  void add_element(pb::Message& m, const pb::FieldDescriptor* f, int like) {
    const pb::Reflection* r = m.GetReflection();
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_MESSAGE: {
        pb::Message* added = r->AddMessage(&m, f);
        if (like >= 0) added->CopyFrom(r->GetRepeatedMessage(m, f, like));
        return;
      }
      case pb::FieldDescriptor::CPPTYPE_DOUBLE:
        r->AddDouble(&m, f, like >= 0 ? r->GetRepeatedDouble(m, f, like) : extreme_double(0.0));
        return;
      case pb::FieldDescriptor::CPPTYPE_STRING:
        r->AddString(&m, f, like >= 0 ? r->GetRepeatedString(m, f, like) : extreme_string());
        return;
      default: return;  // the scene has no other repeated scalars
    }
  }

  double extreme_double(double current) {
    static const double kValues[] = {0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, -1e300,
                                     std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                                     1.45e-5, 1e-9, 1e-2, 100.0};
    switch (below(3)) {
      case 0: return current * (coin() ? 2.0 : 0.5);
      case 1: return current * 1e6;
      default: return kValues[below(std::size(kValues))];
    }
  }

  std::string extreme_string() {
    static const char* const kValues[] = {"", "a/b", "..", "probe_0001", "cluster_0001", "off", "on", "linear",
                                          "random", "rk4", "drag", "\xff\xfe", "inlet"};
    if (below(6) == 0) return std::string(below(2) == 0 ? 65 : 300, 'x');
    return kValues[below(std::size(kValues))];
  }

  // Sets field f (element `index` when repeated) to an extreme value.
  void set_scalar(pb::Message& m, const pb::FieldDescriptor* f, int index) {
    const pb::Reflection* r = m.GetReflection();
    static const std::int64_t kInts[] = {0, -1, 1, 2, 1000, 1001, 100000, 100001, 2147483647, -2147483648LL};
    switch (f->cpp_type()) {
      case pb::FieldDescriptor::CPPTYPE_DOUBLE: {
        const double now = index >= 0 ? r->GetRepeatedDouble(m, f, index) : r->GetDouble(m, f);
        const double v = extreme_double(now);
        index >= 0 ? r->SetRepeatedDouble(&m, f, index, v) : r->SetDouble(&m, f, v);
        return;
      }
      case pb::FieldDescriptor::CPPTYPE_INT32:
        r->SetInt32(&m, f, static_cast<std::int32_t>(kInts[below(std::size(kInts))]));
        return;
      case pb::FieldDescriptor::CPPTYPE_INT64:
        r->SetInt64(&m, f, coin() ? kInts[below(std::size(kInts))] : std::numeric_limits<std::int64_t>::max());
        return;
      case pb::FieldDescriptor::CPPTYPE_UINT64:
        r->SetUInt64(&m, f, coin() ? random_() : std::numeric_limits<std::uint64_t>::max());
        return;
      case pb::FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(&m, f, static_cast<std::uint32_t>(random_())); return;
      case pb::FieldDescriptor::CPPTYPE_BOOL: r->SetBool(&m, f, coin()); return;
      case pb::FieldDescriptor::CPPTYPE_STRING: {
        const std::string v = extreme_string();
        index >= 0 ? r->SetRepeatedString(&m, f, index, v) : r->SetString(&m, f, v);
        return;
      }
      case pb::FieldDescriptor::CPPTYPE_ENUM: {
        const auto* e = f->enum_type();
        r->SetEnum(&m, f, e->value(static_cast<int>(below(static_cast<std::size_t>(e->value_count())))));
        return;
      }
      default: return;
    }
  }

  std::mt19937_64 random_;
};

TEST(SceneFuzz, BoundedMutationsOfTheCorpusNeverCrashAndAcceptOnlyCappedScenes) {
  const std::vector<std::string> seeds = corpus();
  ASSERT_GE(seeds.size(), 8u) << "corpus in " << SONODEM_FUZZ_CORPUS_DIR;
  Mutator mutate(kSeed);
  int parsed = 0, accepted = 0;
  for (int i = 0; i < kIterations; ++i) {
    const std::string& seed = seeds[mutate.below(seeds.size())];
    std::string input;
    fuzz::AdmissionOutcome outcome;
    if (mutate.coin()) {
      input = mutate.mutate_text(seed);
      outcome = fuzz::admit_json(input);
    } else {
      v1::Scene scene;
      try {
        scene = io::parse_scene_json(seed);
      } catch (const io::SceneFormatError&) {
        continue;  // a seed that is not a scene (libFuzzer keeps some): mutated as text only
      }
      mutate.mutate_message(scene);
      input = scene.ShortDebugString().substr(0, 2000);
      outcome = fuzz::admit_message(scene);
    }
    parsed += outcome.parsed;
    accepted += outcome.accepted;
    EXPECT_EQ(outcome.problem, "") << "iteration " << i << "\ninput: " << input;
  }
  // The mutations must reach admission and sometimes get through it, or
  // the fuzzer tests nothing.
  EXPECT_GT(parsed, kIterations / 4);
  EXPECT_GT(accepted, kIterations / 50);
  RecordProperty("parsed", parsed);
  RecordProperty("accepted", accepted);
}

}  // namespace
}  // namespace sonodem
