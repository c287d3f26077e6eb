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

// The paper scenario with rk45, streamed at once into DIR/engine.h5 by the engine's
// RunStreamWriter (compression 0 if asked, else its default) and into DIR/bare.h5 by the
// bare writer; with_steps: the accepted steps and the events too.
struct BothWritten {
  Attributes group_attributes;
  int chunks = 0;  // streamed to both
};
BothWritten write_both(const fs::path& dir, bool uncompressed, bool with_steps) {
  fs::create_directories(dir);
  const quadsim::config::LoadedConfig cfg = quadsim::config::load_config(std::nullopt, {"integrator.name=rk45"});
  const Attributes file_attributes = quadsim::ensemble::program_file_attributes(cfg, "simulate");
  quadsim::ResultsFile results = quadsim::ResultsFile::create(dir / "engine.h5", /*overwrite=*/true);
  if (uncompressed) results.set_compression(0);
  results.set_file_attributes(file_attributes);
  quadsim::RunStreamWriter engine(results, "run", with_steps, with_steps);
  quadsim::bench::BareHdf5Writer bare(dir / "bare.h5", "run", file_attributes);
  TeeSink tee(engine, bare);
  quadsim::RunOptions options;
  options.sink = &tee;
  options.record_steps = with_steps;
  const RunResult run = quadsim::simulate(cfg.scenario, options);
  const Attributes attributes = quadsim::ensemble::run_attributes(cfg.scenario, run);
  engine.finish(run, attributes);
  results.commit();
  BothWritten out{quadsim::run_group_attributes(run, attributes), tee.chunks};
  bare.finish(out.group_attributes);
  return out;
}

TEST(BareHdf5Writer, WritesTheFileOfTheEnginesRunStreamWriter) {
  const fs::path dir = fs::temp_directory_path() / ("quadsim_bare_hdf5_" + std::to_string(::getpid()));
  const BothWritten written = write_both(dir, /*uncompressed=*/true, /*with_steps=*/false);
  const Attributes& group_attributes = written.group_attributes;
  EXPECT_EQ(written.chunks, 2);  // 2001 rows: one whole chunk of 1024 rows streamed during the run, then the rest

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

// The dimension scales' attributes are written by hand, each once (docs/performance.md
// §11). A copy of each file has them remade by the high-level library: every scale's
// CLASS and NAME by H5DSset_scale, every attachment by H5DSattach_scale. The two must
// agree as the H5DS functions see them (H5DSis_attached for every dataset, scale and
// axis, H5DSget_num_scales, H5DSget_scale_name) and attribute by attribute: the same
// types (H5Tequal), dataspaces and values.
struct ScaleLayout {
  std::vector<std::string> datasets, scales;
  std::map<std::string, std::vector<std::vector<std::string>>> attached;  // dataset: per axis, its scales
};

herr_t collect_dataset_name(hid_t, const char* name, const H5O_info_t* info, void* out) {
  if (info->type == H5O_TYPE_DATASET) static_cast<std::vector<std::string>*>(out)->push_back(std::string("/") + name);
  return 0;
}

herr_t collect_scale_path(hid_t, unsigned, hid_t scale, void* out) {
  char name[256] = "";
  H5Iget_name(scale, name, sizeof name);
  static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

int rank_of(hid_t dataset) {
  const hid_t space = H5Dget_space(dataset);
  const int rank = H5Sget_simple_extent_ndims(space);
  H5Sclose(space);
  return rank;
}

ScaleLayout scale_layout(hid_t file) {
  ScaleLayout layout;
  std::vector<std::string> all;
  H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, collect_dataset_name, &all, H5O_INFO_BASIC);
  for (const std::string& path : all) {
    const hid_t dataset = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
    if (H5DSis_scale(dataset) > 0) {
      layout.scales.push_back(path);
    } else {
      layout.datasets.push_back(path);
      if (H5Aexists(dataset, "DIMENSION_LIST") > 0)
        for (int axis = 0; axis < rank_of(dataset); ++axis)
          H5DSiterate_scales(dataset, static_cast<unsigned>(axis), nullptr, collect_scale_path,
                             &layout.attached[path].emplace_back());
    }
    H5Dclose(dataset);
  }
  return layout;
}

// The scales of `path` remade by the high-level library in a copy of it.
void remake_scales_with_h5ds(const fs::path& path, const fs::path& copy) {
  fs::copy_file(path, copy, fs::copy_options::overwrite_existing);
  const hid_t file = H5Fopen(copy.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0) << copy;
  const ScaleLayout layout = scale_layout(file);
  for (const auto& [name, axes] : layout.attached) {
    const hid_t dataset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    EXPECT_GE(H5Adelete(dataset, "DIMENSION_LIST"), 0) << name;
    H5Dclose(dataset);
  }
  for (const std::string& name : layout.scales) {
    const hid_t scale = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    for (const char* attribute : {"REFERENCE_LIST", "CLASS", "NAME"}) EXPECT_GE(H5Adelete(scale, attribute), 0) << name;
    EXPECT_GE(H5DSset_scale(scale, name.substr(name.rfind('/') + 1).c_str()), 0) << name;
    H5Dclose(scale);
  }
  for (const auto& [name, axes] : layout.attached) {
    const hid_t dataset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    for (std::size_t axis = 0; axis < axes.size(); ++axis)
      for (const std::string& scale_name : axes[axis]) {
        const hid_t scale = H5Dopen2(file, scale_name.c_str(), H5P_DEFAULT);
        EXPECT_GE(H5DSattach_scale(dataset, scale, static_cast<unsigned>(axis)), 0) << name << " " << scale_name;
        H5Dclose(scale);
      }
    H5Dclose(dataset);
  }
  H5Fclose(file);
}

// The file type and dataspace extent of an attribute, compared between two files.
void expect_same_type_and_space(hid_t object, hid_t reference, const char* name, const std::string& where) {
  const hid_t a = H5Aopen(object, name, H5P_DEFAULT), b = H5Aopen(reference, name, H5P_DEFAULT);
  ASSERT_GE(a, 0) << where << " " << name;
  ASSERT_GE(b, 0) << where << " " << name;
  const hid_t type_a = H5Aget_type(a), type_b = H5Aget_type(b);
  EXPECT_GT(H5Tequal(type_a, type_b), 0) << where << " " << name;
  EXPECT_EQ(H5Tget_size(type_a), H5Tget_size(type_b)) << where << " " << name;
  const hid_t space_a = H5Aget_space(a), space_b = H5Aget_space(b);
  EXPECT_GT(H5Sextent_equal(space_a, space_b), 0) << where << " " << name;
  H5Sclose(space_a);
  H5Sclose(space_b);
  H5Tclose(type_a);
  H5Tclose(type_b);
  H5Aclose(a);
  H5Aclose(b);
}

void expect_scales_of_h5ds(const fs::path& path) {
  const fs::path copy = path.parent_path() / ("h5ds_" + path.filename().string());
  remake_scales_with_h5ds(path, copy);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t reference = H5Fopen(copy.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const ScaleLayout layout = scale_layout(file);
  const ScaleLayout remade = scale_layout(reference);
  EXPECT_EQ(layout.datasets, remade.datasets) << path;
  EXPECT_EQ(layout.scales, remade.scales) << path;
  EXPECT_EQ(layout.attached, remade.attached) << path;
  EXPECT_GE(layout.scales.size(), 7u) << path;  // t and the column names of the six grid tables
  for (const std::string& name : layout.datasets) {
    const hid_t dataset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    const hid_t dataset_ref = H5Dopen2(reference, name.c_str(), H5P_DEFAULT);
    const bool has_scales = layout.attached.contains(name);
    EXPECT_EQ(H5Aexists(dataset, "DIMENSION_LIST") > 0, H5Aexists(dataset_ref, "DIMENSION_LIST") > 0) << name;
    if (has_scales) expect_same_type_and_space(dataset, dataset_ref, "DIMENSION_LIST", name);
    for (int axis = 0; axis < rank_of(dataset); ++axis) {
      const unsigned a = static_cast<unsigned>(axis);
      EXPECT_EQ(H5DSget_num_scales(dataset, a), H5DSget_num_scales(dataset_ref, a)) << name << " axis " << axis;
      if (has_scales) {
        EXPECT_EQ(H5DSget_num_scales(dataset, a), 1) << name << " axis " << axis;
      }
      for (const std::string& scale_name : layout.scales) {
        const hid_t scale = H5Dopen2(file, scale_name.c_str(), H5P_DEFAULT);
        const hid_t scale_ref = H5Dopen2(reference, scale_name.c_str(), H5P_DEFAULT);
        const htri_t attached = H5DSis_attached(dataset, scale, a);
        EXPECT_GE(attached, 0) << name << " " << scale_name;
        EXPECT_EQ(attached, H5DSis_attached(dataset_ref, scale_ref, a)) << name << " axis " << axis << " " << scale_name;
        H5Dclose(scale);
        H5Dclose(scale_ref);
      }
    }
    H5Dclose(dataset);
    H5Dclose(dataset_ref);
  }
  for (const std::string& name : layout.scales) {
    const hid_t scale = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    const hid_t scale_ref = H5Dopen2(reference, name.c_str(), H5P_DEFAULT);
    char got[256] = "", want[256] = "";
    EXPECT_GT(H5DSget_scale_name(scale, got, sizeof got), 0) << name;
    H5DSget_scale_name(scale_ref, want, sizeof want);
    EXPECT_STREQ(got, want) << name;
    for (const char* attribute : {"CLASS", "NAME", "REFERENCE_LIST"})
      expect_same_type_and_space(scale, scale_ref, attribute, name);
    H5Dclose(scale);
    H5Dclose(scale_ref);
  }
  H5Fclose(reference);
  H5Fclose(file);
  // And every attribute's value (REFERENCE_LIST's entries as the datasets and axes named).
  const auto objects = read_objects(path), remade_objects = read_objects(copy);
  ASSERT_EQ(objects.size(), remade_objects.size());
  for (const auto& [name, record] : objects) {
    ASSERT_TRUE(remade_objects.contains(name)) << name;
    EXPECT_EQ(record.attributes, remade_objects.at(name).attributes) << name;
  }
}

TEST(BareHdf5Writer, DimensionScalesAreThoseOfTheHighLevelLibrary) {
  const fs::path dir = fs::temp_directory_path() / ("quadsim_bare_hdf5_scales_" + std::to_string(::getpid()));
  write_both(dir, /*uncompressed=*/false, /*with_steps=*/true);  // the whole layout: events and steps/ too
  expect_scales_of_h5ds(dir / "engine.h5");
  expect_scales_of_h5ds(dir / "bare.h5");
  fs::remove_all(dir);
}

}  // namespace
