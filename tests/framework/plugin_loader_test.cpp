// Plugin loading: the descriptor check before any plugin code runs, dlerror reporting, search
// order, and plugin commands.
#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "topspin/plugin_loader.h"
#include "topspin/version.h"

using namespace topspin;
using ::testing::HasSubstr;

namespace {
const std::string kPlugins = TOPSPIN_TEST_PLUGINS;
std::string plugin(const std::string& folder, const std::string& name) {
  return kPlugins + "/" + folder + "/libtopspin-" + name + ".so";
}
std::string load_error(const std::string& file) {
  PluginSet set;
  try {
    set.load_file(file);
  } catch (const PluginLoadError& e) {
    return e.what();
  }
  return "";
}
std::string load_error_in(PluginSet& set, const std::string& file) {
  try {
    set.load_file(file);
  } catch (const PluginLoadError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(PluginDescriptor, IsReadFromTheFileWithoutLoadingIt) {
  const PluginDescriptorInfo info = read_plugin_descriptor(plugin("good_a", "good"));
  EXPECT_EQ(info.abi_version, static_cast<unsigned>(TOPSPIN_PLUGIN_ABI_VERSION));
  EXPECT_EQ(info.framework_version, TOPSPIN_VERSION_STRING);
  EXPECT_EQ(info.compiler, TOPSPIN_COMPILER_ID);
  EXPECT_EQ(info.name, "good");
  EXPECT_EQ(info.version, "1.0.0");
  EXPECT_FALSE(check_plugin_descriptor(info).has_value());
}

TEST(PluginLoader, LoadsNodeTypesAndCommands) {
  PluginSet set;
  const LoadedPlugin& p = set.load_file(plugin("good_a", "good"));
  EXPECT_EQ(p.name, "good");
  EXPECT_EQ(p.version, "1.0.0");
  ASSERT_NE(set.find("good/Echo"), nullptr);
  ASSERT_NE(set.find("good/Extra"), nullptr) << "registered with TOPSPIN_REGISTER_NODE in another file";
  EXPECT_EQ(p.node_types.size(), 3u);
  EXPECT_EQ(set.plugin_of("good/Echo"), "good");
  const PluginCommand* c = set.find_command("good-hello");
  ASSERT_NE(c, nullptr);
  std::ostringstream out, err;
  EXPECT_EQ(c->run({"a", "b"}, out, err), 0);
  EXPECT_EQ(out.str(), "hello a b\n");
}

TEST(PluginLoader, RefusesAMessageTypeThatAnotherPluginDefinesDifferently) {
  PluginSet set;
  set.load_file(plugin("message_v1", "message_v1"));
  // The same definition in another plugin is the normal case: both share one registry entry.
  EXPECT_NO_THROW(set.load_file(plugin("message_v1_again", "message_v1_again")));
  const std::string error = load_error_in(set, plugin("message_v2", "message_v2"));
  EXPECT_THAT(error, HasSubstr("test.Shared"));
  EXPECT_THAT(error, HasSubstr("plugin 'message_v2'"));
  EXPECT_THAT(error, HasSubstr("plugin 'message_v1'"));
  EXPECT_THAT(error, HasSubstr("rebuild both"));
  EXPECT_EQ(set.find("message_v2/Source"), nullptr) << "a refused plugin leaves no node types behind";
  ASSERT_NE(MessageRegistry::global().find("test.Shared"), nullptr);
  EXPECT_EQ(MessageRegistry::global().find("test.Shared")->schema["properties"].size(), 1u)
      << "the first definition stays";
}

TEST(MessageRegistry, ComparesFieldsAndSizeButNotTheDocText) {
  MessageRegistry registry;
  MessageType a;
  a.name = "test.Local";
  a.size = 16;
  a.schema = {{"type", "object"}, {"description", "first wording"}, {"properties", {{"x", {{"type", "number"}}}}}};
  {
    const MessageRegistry::OriginScope origin("plugin 'one'");
    EXPECT_EQ(registry.add(a).origin, "plugin 'one'");
  }
  MessageType reworded = a;
  reworded.schema["description"] = "second wording";
  EXPECT_NO_THROW(registry.add(reworded));
  MessageType bigger = a;
  bigger.size = 24;
  {
    const MessageRegistry::OriginScope origin("plugin 'two'");
    try {
      registry.add(bigger);
      FAIL() << "a different size must be refused";
    } catch (const std::logic_error& e) {
      EXPECT_THAT(std::string(e.what()), HasSubstr("plugin 'two'"));
      EXPECT_THAT(std::string(e.what()), HasSubstr("plugin 'one'"));
      EXPECT_THAT(std::string(e.what()), HasSubstr("24 and 16 bytes"));
    }
  }
  MessageType renamed_field = a;
  renamed_field.schema["properties"] = {{"y", {{"type", "number"}}}};
  EXPECT_THROW(registry.add(renamed_field), std::logic_error);
}

TEST(PluginLoader, RefusesAWrongAbiVersionBeforeRunningAnyPluginCode) {
  // The mismatched plugin aborts in a global constructor: reaching the next line proves it was
  // never loaded.
  const std::string file = plugin("bad_abi", "mismatched");
  const std::string e = load_error(file);
  EXPECT_THAT(e, HasSubstr(file));
  EXPECT_THAT(e, HasSubstr("ABI version 99"));
  EXPECT_THAT(e, HasSubstr("ABI version " + std::to_string(TOPSPIN_PLUGIN_ABI_VERSION)));
}

TEST(PluginLoader, RefusesAWrongFrameworkVersionNamingBoth) {
  const std::string file = plugin("bad_version", "mismatched");
  const std::string e = load_error(file);
  EXPECT_THAT(e, HasSubstr(file));
  EXPECT_THAT(e, HasSubstr("topspin 0.0.1"));
  EXPECT_THAT(e, HasSubstr(std::string("topspin ") + TOPSPIN_VERSION_STRING));
}

TEST(PluginLoader, UndefinedSymbolGivesTheDlerrorTextAndTheFile) {
  const std::string file = plugin("undefined", "undefined_symbol");
  const std::string e = load_error(file);
  EXPECT_THAT(e, HasSubstr(file));
  EXPECT_THAT(e, HasSubstr("undefined symbol: topspin_test_function_that_does_not_exist"));
}

TEST(PluginLoader, MissingLibraryGivesTheDlerrorTextAndTheFile) {
  const std::string file = plugin("missing_lib", "missing_library");
  const std::string e = load_error(file);
  EXPECT_THAT(e, HasSubstr(file));
  EXPECT_THAT(e, HasSubstr("libtopspin_test_dep.so: cannot open shared object file"));
}

TEST(PluginLoader, NonPluginsAndGarbageAreRefusedWithoutCrashing) {
  EXPECT_THAT(load_error(kPlugins + "/deps/libtopspin_test_dep.so"), HasSubstr("no exported symbol 'topspin_plugin_v1'"));
  const std::string text = ::testing::TempDir() + "/libtopspin-text.so";
  std::ofstream(text) << "not an ELF file";
  EXPECT_THAT(load_error(text), HasSubstr("not an ELF shared object"));
  // Every truncation of a real plugin file is refused with an error, never a crash.
  std::ifstream in(plugin("good_a", "good"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = ::testing::TempDir() + "/libtopspin-cut.so";
  for (std::size_t len : {std::size_t{10}, std::size_t{64}, std::size_t{700}, bytes.size() / 3, bytes.size() - 1}) {
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, len);
    EXPECT_THROW(read_plugin_descriptor(cut), PluginLoadError) << len;
  }
  EXPECT_THAT(load_error(::testing::TempDir() + "/does-not-exist.so"), HasSubstr("cannot open"));
}

TEST(PluginLoader, EarlierFoldersWinAndRefusalsAreReportedPerFile) {
  PluginSet set;
  auto errors = set.load_folder(kPlugins + "/good_b");
  EXPECT_TRUE(errors.empty());
  errors = set.load_folder(kPlugins + "/good_a");  // same plugin name: skipped, not an error
  EXPECT_TRUE(errors.empty());
  ASSERT_EQ(set.plugins().size(), 1u);
  EXPECT_EQ(set.plugins()[0].version, "2.0.0");
  errors = set.load_folder(kPlugins + "/bad_abi");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr(plugin("bad_abi", "mismatched")));
  errors = set.load_folder(kPlugins + "/no-such-folder");
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_THAT(errors[0], HasSubstr("does not exist"));
}

TEST(PluginLoader, SearchPathIsBuildFolderThenEnvironment) {
  setenv("TOPSPIN_PLUGIN_PATH", (kPlugins + "/good_b:" + kPlugins + "/good_a").c_str(), 1);
  const auto path = PluginSet::default_search_path();
  unsetenv("TOPSPIN_PLUGIN_PATH");
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(std::filesystem::weakly_canonical(path[0]), std::filesystem::weakly_canonical(TOPSPIN_TEST_PLUGIN_DIR));
  EXPECT_EQ(path[1], kPlugins + "/good_b");
  EXPECT_EQ(path[2], kPlugins + "/good_a");
}
