// The bare writer (the floor the results writer is timed against, docs/performance.md
// §11) writes the same file as the engine's RunStreamWriter: the same objects, the same
// attributes with the same types and values, the same dataset shapes, chunks and values
// bit for bit, from the same streamed run.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <H5DSpublic.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "quadsim/bench/bare_hdf5/bare_hdf5_writer.hpp"
#include "quadsim/engine/simulation.hpp"
#include "quadsim/config/toml.hpp"
#include "quadsim/experiments/common/reporting.hpp"
#include "quadsim/io/run_schema.hpp"

namespace {

namespace fs = std::filesystem;
using quadsim::Attributes;
using quadsim::RunResult;
using quadsim::RunSink;

class TeeSink final : public RunSink {
 public:
  TeeSink(RunSink& a, RunSink& b) : a_(a), b_(b) {}
  void begin(const RunResult& layout) override {
    a_.begin(layout);
    b_.begin(layout);
  }
  void append(const RunResult& chunk) override {
    ++chunks;
    a_.append(chunk);
    b_.append(chunk);
  }
  int chunks = 0;

 private:
  RunSink &a_, &b_;
};

// Everything of one object that the layout fixes, as text (attribute values as their
// bytes in the file's type, read back in memory types of the same size).
struct ObjectRecord {
  std::string kind;
  std::map<std::string, std::string> attributes;
  std::vector<hsize_t> dims, chunk;
  std::vector<double> values;
  std::vector<std::string> strings;  // a string dataset's values
  int fill_time = -1;
};

// The name of the object an object reference points to, from `object`'s file.
std::string referenced_name(hid_t object, const hobj_ref_t& reference) {
  const hid_t target = H5Rdereference2(object, H5P_DEFAULT, H5R_OBJECT, &reference);
  char name[256] = "";
  H5Iget_name(target, name, sizeof name);
  H5Oclose(target);
  return name;
}

// The dimension scales' attributes hold object references, file addresses that two files
// need not share: they are compared as the names they point to. DIMENSION_LIST (on a
// dataset): the scales attached to each axis; REFERENCE_LIST (on a scale): the datasets
// and axes it is attached to.
herr_t collect_scale_name(hid_t, unsigned, hid_t scale, void* out) {
  char name[256] = "";
  H5Iget_name(scale, name, sizeof name);
  *static_cast<std::string*>(out) += std::string(name) + ";";
  return 0;
}

std::string references_text(hid_t object, const char* name) {
  std::string text;
  if (std::strcmp(name, "DIMENSION_LIST") == 0) {
    const hid_t space = H5Dget_space(object);
    const int rank = H5Sget_simple_extent_ndims(space);
    H5Sclose(space);
    for (int axis = 0; axis < rank; ++axis) {
      text += "axis " + std::to_string(axis) + ": ";
      H5DSiterate_scales(object, static_cast<unsigned>(axis), nullptr, collect_scale_name, &text);
    }
    return text;
  }
  struct Entry {
    hobj_ref_t dataset;
    int axis;
  };
  const hid_t attribute = H5Aopen(object, name, H5P_DEFAULT);
  const hid_t space = H5Aget_space(attribute);
  std::vector<Entry> entries(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  const hid_t type = H5Tcreate(H5T_COMPOUND, sizeof(Entry));
  H5Tinsert(type, "dataset", HOFFSET(Entry, dataset), H5T_STD_REF_OBJ);
  H5Tinsert(type, "dimension", HOFFSET(Entry, axis), H5T_NATIVE_INT);
  EXPECT_GE(H5Aread(attribute, type, entries.data()), 0) << name;
  std::vector<std::string> names;
  for (const Entry& e : entries) names.push_back(referenced_name(object, e.dataset) + " axis " + std::to_string(e.axis));
  std::sort(names.begin(), names.end());
  for (const std::string& n : names) text += n + ";";
  H5Tclose(type);
  H5Sclose(space);
  H5Aclose(attribute);
  return text;
}

std::string attribute_text(hid_t object, const char* name) {
  if (std::strcmp(name, "DIMENSION_LIST") == 0 || std::strcmp(name, "REFERENCE_LIST") == 0)
    return references_text(object, name);
  const hid_t attribute = H5Aopen(object, name, H5P_DEFAULT);
  const hid_t type = H5Aget_type(attribute);
  const hid_t space = H5Aget_space(attribute);
  const H5S_class_t space_class = H5Sget_simple_extent_type(space);
  const hssize_t n = space_class == H5S_NULL ? 0 : H5Sget_simple_extent_npoints(space);
  std::string text = "class " + std::to_string(H5Tget_class(type)) + " size " + std::to_string(H5Tget_size(type)) +
                     " space " + std::to_string(space_class) + " n " + std::to_string(n) + ":";
  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) <= 0) {  // a scale's CLASS and NAME (H5DS's)
    std::vector<char> bytes(H5Tget_size(type));
    H5Aread(attribute, type, bytes.data());
    text += std::string(bytes.begin(), bytes.end());
  } else if (H5Tget_class(type) == H5T_STRING) {
    EXPECT_EQ(H5Tget_cset(type), H5T_CSET_UTF8) << name;
    char* value = nullptr;
    H5Aread(attribute, type, &value);
    text += value != nullptr ? value : "(null)";
    H5free_memory(value);
  } else if (n > 0) {
    std::vector<char> bytes(static_cast<std::size_t>(n) * H5Tget_size(type));
    H5Aread(attribute, type, bytes.data());
    text += std::string(bytes.begin(), bytes.end());
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Aclose(attribute);
  return text;
}

herr_t collect_attribute(hid_t object, const char* name, const H5A_info_t*, void* out) {
  static_cast<ObjectRecord*>(out)->attributes[name] = attribute_text(object, name);
  return 0;
}

herr_t collect_object(hid_t root, const char* name, const H5O_info_t* info, void* out) {
  auto& objects = *static_cast<std::map<std::string, ObjectRecord>*>(out);
  ObjectRecord record;
  const hid_t object = H5Oopen(root, name, H5P_DEFAULT);
  H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_attribute, &record);
  record.kind = info->type == H5O_TYPE_GROUP ? "group" : info->type == H5O_TYPE_DATASET ? "dataset" : "other";
  if (info->type == H5O_TYPE_DATASET) {
    const hid_t space = H5Dget_space(object);
    record.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
    H5Sget_simple_extent_dims(space, record.dims.data(), nullptr);
    hsize_t count = 1;
    for (const hsize_t d : record.dims) count *= d;
    const hid_t type = H5Dget_type(object);
    if (H5Tget_class(type) == H5T_STRING) {
      EXPECT_GT(H5Tis_variable_str(type), 0) << name;
      EXPECT_EQ(H5Tget_cset(type), H5T_CSET_UTF8) << name;
      std::vector<char*> text(count, nullptr);
      if (count > 0) H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data());
      for (char* t : text) {
        record.strings.emplace_back(t != nullptr ? t : "(null)");
        H5free_memory(t);
      }
    } else {
      record.values.resize(count);
      if (count > 0) H5Dread(object, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, record.values.data());
    }
    H5Tclose(type);
    const hid_t dcpl = H5Dget_create_plist(object);
    record.chunk.resize(record.dims.size());
    if (H5Pget_layout(dcpl) == H5D_CHUNKED) H5Pget_chunk(dcpl, static_cast<int>(record.chunk.size()), record.chunk.data());
    H5D_fill_time_t fill_time;
    H5Pget_fill_time(dcpl, &fill_time);
    record.fill_time = fill_time;
    H5Pclose(dcpl);
    H5Sclose(space);
  }
  H5Oclose(object);
  objects[name] = std::move(record);
  return 0;
}

std::map<std::string, ObjectRecord> read_objects(const fs::path& path) {
  std::map<std::string, ObjectRecord> objects;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(file, 0) << path;
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, collect_object, &objects, H5O_INFO_BASIC);
  H5Fclose(file);
  return objects;
}

TEST(BareHdf5Writer, WritesTheFileOfTheEnginesRunStreamWriter) {
  const fs::path dir = fs::temp_directory_path() / ("quadsim_bare_hdf5_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const quadsim::config::LoadedConfig cfg = quadsim::config::load_config(std::nullopt, {"integrator.name=rk45"});
  const Attributes file_attributes = quadsim::ensemble::program_file_attributes(cfg, "simulate");

  quadsim::ResultsFile results = quadsim::ResultsFile::create(dir / "engine.h5", /*overwrite=*/true);
  results.set_compression(0);
  results.set_file_attributes(file_attributes);
  quadsim::RunStreamWriter engine(results, "run", false, false);
  quadsim::bench::BareHdf5Writer bare(dir / "bare.h5", "run", file_attributes);
  TeeSink tee(engine, bare);
  quadsim::RunOptions options;
  options.sink = &tee;
  const RunResult run = quadsim::simulate(cfg.scenario, options);
  const Attributes attributes = quadsim::ensemble::run_attributes(cfg.scenario, run);
  engine.finish(run, attributes);
  results.commit();
  const Attributes group_attributes = quadsim::run_group_attributes(run, attributes);
  bare.finish(group_attributes);
  EXPECT_EQ(tee.chunks, 2);  // 2001 rows: one whole chunk of 1024 rows streamed during the run, then the rest

  const auto expected = read_objects(dir / "engine.h5");
  const auto actual = read_objects(dir / "bare.h5");
  ASSERT_EQ(expected.size(), actual.size());
  EXPECT_EQ(expected.at("runs/run").attributes.size(), group_attributes.size());
  EXPECT_GT(group_attributes.size(), 100u);  // configuration, metrics, status, statistics (docs/results_format.md §4)
  // columns, units, coordinates (its units' coordinate) and DIMENSION_LIST (t, state_column)
  EXPECT_EQ(expected.at("runs/run/state").attributes.size(), 4u);
  EXPECT_EQ(expected.at("runs/run/state").attributes.at("DIMENSION_LIST"),
            "axis 0: /runs/run/t;axis 1: /runs/run/state_column;");
  EXPECT_EQ(expected.at("runs/run/state_column").strings.size(), 12u);
  EXPECT_EQ(expected.at("runs/run/state_unit").strings.at(6), "m");  // x
  EXPECT_EQ(expected.at("runs/run/state").dims, (std::vector<hsize_t>{2001, 12}));
  for (const auto& [name, want] : expected) {
    ASSERT_TRUE(actual.contains(name)) << name;
    const ObjectRecord& got = actual.at(name);
    EXPECT_EQ(got.kind, want.kind) << name;
    EXPECT_EQ(got.attributes, want.attributes) << name;
    EXPECT_EQ(got.dims, want.dims) << name;
    EXPECT_EQ(got.chunk, want.chunk) << name;
    EXPECT_EQ(got.fill_time, want.fill_time) << name;
    EXPECT_EQ(got.strings, want.strings) << name;
    ASSERT_EQ(got.values.size(), want.values.size()) << name;
    EXPECT_EQ(std::memcmp(got.values.data(), want.values.data(), want.values.size() * sizeof(double)), 0) << name;
  }
  fs::remove_all(dir);
}

}  // namespace
