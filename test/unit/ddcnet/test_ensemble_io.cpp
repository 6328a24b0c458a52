// The ensemble file: exact round trip, a one-member ensemble is the single-model file byte for
// byte, single-model files load as one-member ensembles, and truncated, corrupted, miscounted
// and mixed-shape files are rejected naming the source.

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "ddc/ddcnet/ensemble.hpp"
#include "test_helpers.hpp"

namespace ddc::ddcnet {
namespace {

using test::kChecksumBytes;
using test::rewrite_checksum;
using test::TempDir;
using test::tiny_shape;

constexpr std::size_t kCountOffset = 12;  // magic 8, version 4
constexpr std::size_t kFirstLengthOffset = 16;
Ensemble three_members(const NetworkShape& shape = tiny_shape()) {
  return Ensemble({test::random_model(shape, 11), test::random_model(shape, 12), test::random_model(shape, 13)});
}

std::string load_error(std::string_view bytes) {
  try {
    deserialize_ensemble(bytes, "ensemble.bin");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

Eigen::MatrixXd probe_inputs(const NetworkShape& shape) {
  Eigen::MatrixXd inputs = Eigen::MatrixXd::Random(shape.input_size(), 6);
  inputs.bottomRows(shape.horizon * shape.command_dim).array() = 20 + 10 * inputs.bottomRows(shape.horizon).array();
  return inputs;
}

TEST(EnsembleFile, ThreeMembersRoundTripBitForBit) {
  const Ensemble ensemble = three_members();
  const std::string bytes = serialize_ensemble(ensemble);
  EXPECT_EQ(bytes.substr(0, 8), "DDCNETEN");
  const Ensemble back = deserialize_ensemble(bytes, "memory");
  ASSERT_EQ(back.size(), 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(back.members()[static_cast<std::size_t>(k)] == ensemble.members()[static_cast<std::size_t>(k)])
        << "member " << k;
  }
  EXPECT_EQ(back.members()[2].metadata().seed, 13u);
  EXPECT_EQ(serialize_ensemble(back), bytes);
  const Eigen::MatrixXd inputs = probe_inputs(tiny_shape());
  const Eigen::MatrixXd expected = ensemble.predict(inputs);
  const Eigen::MatrixXd got = back.predict(inputs);
  ASSERT_EQ(got.rows(), expected.rows());
  for (Eigen::Index i = 0; i < got.size(); ++i) EXPECT_EQ(got(i), expected(i)) << i;  // bit for bit
  // ... and the mean differs from any one member, so the three members really are used.
  EXPECT_NE(got(0), ensemble.members()[0].predict(inputs)(0));
}

TEST(EnsembleFile, SaveAndLoadRoundTripIsExactAndLeavesNoTemporaryFile) {
  TempDir dir;
  const std::string path = dir.file("ddc.ensemble");
  save_ensemble(Ensemble(test::random_model(tiny_shape(), 3)), path);
  const Ensemble ensemble = three_members();
  save_ensemble(ensemble, path);  // replaces
  const Ensemble back = load_ensemble(path);
  ASSERT_EQ(back.size(), 3);
  EXPECT_TRUE(back.members()[1] == ensemble.members()[1]);
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
  const auto perms = std::filesystem::status(path).permissions();
  EXPECT_NE(perms & std::filesystem::perms::others_read, std::filesystem::perms::none);
}

TEST(EnsembleFile, OneMemberIsTheSingleModelFileByteForByte) {
  const Model model = test::random_model(NetworkShape{}, 21);
  EXPECT_EQ(serialize_ensemble(Ensemble(model)), serialize_model(model));
  TempDir dir;
  save_ensemble(Ensemble(model), dir.file("a.model"));
  save_model(model, dir.file("b.model"));
  std::ifstream a(dir.file("a.model"), std::ios::binary), b(dir.file("b.model"), std::ios::binary);
  const std::string a_bytes((std::istreambuf_iterator<char>(a)), {});
  const std::string b_bytes((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(a_bytes, b_bytes);
  EXPECT_TRUE(load_model(dir.file("a.model")) == model);
}

TEST(EnsembleFile, SingleModelBytesLoadAsAOneMemberEnsemble) {
  const Model model = test::random_model(NetworkShape{}, 22);
  const Ensemble back = deserialize_ensemble(serialize_model(model), "paper.model");
  ASSERT_EQ(back.size(), 1);
  EXPECT_TRUE(back.members().front() == model);
  TempDir dir;
  save_model(model, dir.file("paper.model"));
  const Ensemble loaded = load_ensemble(dir.file("paper.model"));
  ASSERT_EQ(loaded.size(), 1);
  EXPECT_TRUE(loaded.members().front() == model);
  // A corrupt single-model file keeps the model file's message, naming the source.
  std::string bytes = serialize_model(model);
  bytes[30] = static_cast<char>(bytes[30] ^ 0x01);
  EXPECT_EQ(load_error(bytes), "ensemble.bin: corrupted: checksum mismatch");
}

TEST(EnsembleFile, EveryTruncationIsRejectedNamingTheSource) {
  const std::string bytes = serialize_ensemble(three_members());
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    const std::string error = load_error(std::string_view(bytes).substr(0, size));
    EXPECT_EQ(error.rfind("ensemble.bin: ", 0), 0u) << "size " << size << ": " << error;
    if (size >= 8) {
      EXPECT_NE(error.find("truncated"), std::string::npos) << "size " << size << ": " << error;
    }
  }
  EXPECT_NE(load_error(bytes + "x").find("1 unexpected bytes"), std::string::npos);
}

TEST(EnsembleFile, EveryFlippedByteIsRejectedNamingTheSource) {
  const std::string bytes = serialize_ensemble(three_members());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string corrupted = bytes;
    corrupted[i] = static_cast<char>(corrupted[i] ^ 0x10);
    const std::string error = load_error(corrupted);
    EXPECT_EQ(error.rfind("ensemble.bin: ", 0), 0u) << "byte " << i << ": " << error;
  }
  std::string member_byte = bytes;
  member_byte[kFirstLengthOffset + 8 + 40] = static_cast<char>(member_byte[kFirstLengthOffset + 8 + 40] ^ 0x01);  // inside member 0's payload
  EXPECT_EQ(load_error(member_byte), "ensemble.bin: corrupted: checksum mismatch");
  std::string magic = bytes;
  magic[3] = 'X';
  EXPECT_NE(load_error(magic).find("bad magic"), std::string::npos) << load_error(magic);
}

TEST(EnsembleFile, BadMemberCountIsRejected) {
  for (const std::uint32_t count : {0u, 65u, 4u, 2u}) {
    std::string bytes = serialize_ensemble(three_members());
    std::memcpy(bytes.data() + kCountOffset, &count, sizeof count);
    rewrite_checksum(bytes);
    const std::string error = load_error(bytes);
    EXPECT_EQ(error.rfind("ensemble.bin: ", 0), 0u) << count << ": " << error;
    if (count == 0 || count == 65) {
      EXPECT_NE(error.find("bad member count " + std::to_string(count)), std::string::npos) << error;
    }
  }
}

TEST(EnsembleFile, AnInvalidMemberIsNamed) {
  // Member 1's own checksum broken, the ensemble's checksum rewritten: the model error surfaces.
  std::string bytes = serialize_ensemble(three_members());
  std::uint64_t first_length = 0;
  std::memcpy(&first_length, bytes.data() + kFirstLengthOffset, sizeof first_length);
  const std::size_t member1 = kFirstLengthOffset + 8 + first_length + 8;
  bytes[member1 + 30] = static_cast<char>(bytes[member1 + 30] ^ 0x01);
  rewrite_checksum(bytes);
  EXPECT_EQ(load_error(bytes), "ensemble.bin: member 1: corrupted: checksum mismatch");
}

TEST(EnsembleFile, MismatchedMemberShapesAreRejected) {
  NetworkShape other = tiny_shape();
  other.hidden = {5, 3};
  const std::string a = serialize_model(test::random_model(tiny_shape(), 1));
  const std::string b = serialize_model(test::random_model(other, 2));
  std::string bytes = "DDCNETEN";
  const auto put32 = [&](std::uint32_t v) { bytes.append(reinterpret_cast<const char*>(&v), 4); };
  const auto put64 = [&](std::uint64_t v) { bytes.append(reinterpret_cast<const char*>(&v), 8); };
  put32(1);
  put32(2);
  put64(a.size());
  bytes += a;
  put64(b.size());
  bytes += b;
  put64(fnv1a64(bytes));
  const std::string error = load_error(bytes);
  EXPECT_EQ(error.rfind("ensemble.bin: member shapes differ", 0), 0u) << error;
  EXPECT_NE(error.find("member 1"), std::string::npos) << error;
  // With member 1 of member 0's shape the same layout loads: the rejection is the shapes'.
  const std::string c = serialize_model(test::random_model(tiny_shape(), 2));
  std::string good = "DDCNETEN";
  good.append(bytes.data() + 8, 8);  // version, count
  const std::uint64_t a_size = a.size(), c_size = c.size();
  good.append(reinterpret_cast<const char*>(&a_size), 8);
  good += a;
  good.append(reinterpret_cast<const char*>(&c_size), 8);
  good += c;
  const std::uint64_t sum = fnv1a64(good);
  good.append(reinterpret_cast<const char*>(&sum), 8);
  EXPECT_EQ(deserialize_ensemble(good, "good").size(), 2);
}

TEST(EnsembleFile, MissingFileNamesThePath) {
  try {
    load_ensemble("/nonexistent/dir/x.ensemble");
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/dir/x.ensemble: cannot open model file");
  }
}

}  // namespace
}  // namespace ddc::ddcnet
