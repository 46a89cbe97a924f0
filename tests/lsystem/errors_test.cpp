// Bad input: every error is reported with file:line:col, all errors of a file are collected.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "lsystem/derive.h"
#include "lsystem/parse.h"

namespace sylva::lsys {
namespace {

std::vector<Diagnostic> errorsOf(const std::string& text) {
    Result<Grammar> r = parseGrammarString(text, "test.lsys");
    EXPECT_FALSE(r.ok()) << "expected errors in:\n" << text;
    return r.diagnostics;
}

// Checks that exactly one error is reported, at line:col, with `fragment` in its message.
void expectError(const std::string& text, uint32_t line, uint32_t col, const std::string& fragment) {
    std::vector<Diagnostic> ds = errorsOf(text);
    ASSERT_EQ(ds.size(), 1u) << text << "\nfirst: " << (ds.empty() ? "" : ds[0].message);
    EXPECT_EQ(ds[0].file, "test.lsys");
    EXPECT_EQ(ds[0].line, line) << ds[0].message;
    EXPECT_EQ(ds[0].col, col) << ds[0].message;
    EXPECT_NE(ds[0].message.find(fragment), std::string::npos)
        << "message: " << ds[0].message << "\nexpected to contain: " << fragment;
}

TEST(ParseErrors, UnknownStatementSuggestsNearestKeyword) {
    expectError("derivaton length: 3\naxiom: F\n", 1, 1,
                "unknown statement 'derivaton length'; did you mean 'derivation length'?");
    expectError("axiom: F\nendlsytem\n", 2, 1, "did you mean 'endlsystem'?");
    expectError("axiom: F\n  ignroe: + -\n", 2, 3, "did you mean 'ignore'?");
}

TEST(ParseErrors, UnknownStatementWithoutNearKeyword) {
    expectError("axiom: F\ncompletely different words: 3\n", 2, 1,
                "unknown statement 'completely different words'");
}

TEST(ParseErrors, UnbalancedBracketsInAxiom) {
    expectError("axiom: F[+F\n", 1, 9, "unmatched '['");
    expectError("axiom: F]F\n", 1, 9, "unmatched ']'");
}

TEST(ParseErrors, UnbalancedBracketsInSuccessor) {
    expectError("axiom: F\nF --> F[+F\n", 2, 8, "unmatched '[' in the successor");
    expectError("axiom: F\nF --> F]F\n", 2, 8, "unmatched ']' in the successor");
}

TEST(ParseErrors, UnbalancedParentheses) {
    expectError("axiom: F(1\n", 1, 9, "unmatched '('");
    expectError("axiom: F\nF --> F(1))\n", 2, 11, "unmatched ')'");
    expectError("axiom: A(1)\nA(x) --> B((x+1)\n", 2, 11, "unmatched '('");
}

TEST(ParseErrors, PredecessorParametersMustBePlainNames) {
    expectError("axiom: A(1)\nA(x+1) --> B\n", 2, 3,
                "formal parameter of the predecessor must be a plain name, found 'x+1'");
    expectError("axiom: A(1)\nB(2) < A(x) --> B\n", 2, 3,
                "formal parameter of the left context must be a plain name, found '2'");
}

TEST(ParseErrors, UndefinedName) {
    expectError("axiom: A(1)\nA(x) --> B(y)\n", 2, 12, "undefined name 'y'");
    expectError("axiom: A(1)\nA(x) : z > 1 --> B\n", 2, 8, "undefined name 'z'");
}

TEST(ParseErrors, FunctionArity) {
    expectError("axiom: A(1)\nA(x) --> B(sin(x, 2))\n", 2, 12,
                "function 'sin' takes 1 argument, given 2");
    expectError("axiom: A(1)\nA(x) --> B(max(x))\n", 2, 12,
                "function 'max' takes 2 arguments, given 1");
    expectError("axiom: A(1)\nA(x) --> B(frobnicate(x))\n", 2, 12, "unknown function 'frobnicate'");
}

TEST(ParseErrors, MissingArrow) {
    expectError("axiom: F\nF F[+F]F\n", 2, 1, "production without '-->'");
    expectError("axiom: A(1)\nA(x) : x > 1 B(x)\n", 2, 1, "production without '-->'");
}

TEST(ParseErrors, ProbabilityMustBePositive) {
    expectError("axiom: F\nF --> F : -5\n", 2, 11, "probability must be a positive number");
    expectError("axiom: F\nF --> F : 0\n", 2, 11, "probability must be a positive number");
    expectError("axiom: F\nF --> F : abc\n", 2, 11, "probability must be a positive number");
}

TEST(ParseErrors, MissingAxiom) {
    Result<Grammar> r = parseGrammarString("F --> FF\n", "test.lsys");
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_NE(r.diagnostics[0].message.find("no axiom"), std::string::npos);
}

TEST(ParseErrors, EveryErrorOfTheFileIsReported) {
    std::vector<Diagnostic> ds = errorsOf(
        "derivaton length: 3\n"
        "axiom: A(1)\n"
        "A(x) --> B(y)\n"
        "A(x+1) --> B\n"
        "F --> F : -1\n");
    ASSERT_EQ(ds.size(), 4u);
    EXPECT_EQ(ds[0].line, 1u);
    EXPECT_EQ(ds[1].line, 3u);
    EXPECT_EQ(ds[2].line, 4u);
    EXPECT_EQ(ds[3].line, 5u);
}

TEST(ParseErrors, DiagnosticFormatShowsLineAndCaret) {
    std::vector<Diagnostic> ds = errorsOf("axiom: A(1)\nA(x) --> B(y)\n");
    ASSERT_EQ(ds.size(), 1u);
    EXPECT_EQ(formatDiagnostic(ds[0]),
              "test.lsys:2:12: error: undefined name 'y'\n"
              "  A(x) --> B(y)\n"
              "             ^\n");
}

class IncludeErrors : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = std::filesystem::temp_directory_path() /
               ("sylva_include_test_" + std::to_string(::getpid()));
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override { std::filesystem::remove_all(dir_); }
    void write(const std::string& name, const std::string& text) {
        std::ofstream(dir_ / name) << text;
    }
    std::filesystem::path dir_;
};

TEST_F(IncludeErrors, MissingIncludeNamesTheFileAtTheDirective) {
    write("main.lsys", "axiom: F\n#include \"nope.lsys\"\n");
    Result<Grammar> r = parseGrammarFile(dir_ / "main.lsys");
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_EQ(r.diagnostics[0].line, 2u);
    EXPECT_EQ(r.diagnostics[0].col, 1u);
    EXPECT_NE(r.diagnostics[0].message.find("cannot open include file 'nope.lsys'"),
              std::string::npos);
}

TEST_F(IncludeErrors, CyclicIncludeIsAnError) {
    write("a.lsys", "axiom: F\n#include \"b.lsys\"\n");
    write("b.lsys", "F --> FF\n#include \"a.lsys\"\n");
    Result<Grammar> r = parseGrammarFile(dir_ / "a.lsys");
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_NE(r.diagnostics[0].message.find("include cycle: a.lsys -> b.lsys -> a.lsys"),
              std::string::npos)
        << r.diagnostics[0].message;
    EXPECT_NE(r.diagnostics[0].file.find("b.lsys"), std::string::npos);
    EXPECT_EQ(r.diagnostics[0].line, 2u);
}

TEST_F(IncludeErrors, ErrorsInIncludedFilesNameThatFile) {
    write("main.lsys", "axiom: A(1)\n#include \"rules.lsys\"\n");
    write("rules.lsys", "\nA(x) --> B(q)\n");
    Result<Grammar> r = parseGrammarFile(dir_ / "main.lsys");
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_EQ(r.diagnostics[0].file, "rules.lsys");
    EXPECT_EQ(r.diagnostics[0].line, 2u);
    EXPECT_EQ(r.diagnostics[0].col, 12u);
}

TEST_F(IncludeErrors, MissingGrammarFile) {
    Result<Grammar> r = parseGrammarFile(dir_ / "absent.lsys");
    ASSERT_EQ(r.diagnostics.size(), 1u);
    EXPECT_NE(r.diagnostics[0].message.find("cannot open"), std::string::npos);
}

TEST(DeriveErrors, NanParameterNamesProductionAndStep) {
    Result<Grammar> g = parseGrammarString(
        "axiom: A(2)\n"
        "A(x) : x > 0 --> A(x-1)\n"
        "A(x) : x <= 0 --> A(sqrt(x-1))\n",
        "test.lsys");
    ASSERT_TRUE(g.ok());
    DeriveOptions o;
    o.steps = 5;
    Result<LString> r = derive(*g.value, o);
    ASSERT_FALSE(r.ok());
    ASSERT_EQ(r.diagnostics.size(), 1u);
    const Diagnostic& d = r.diagnostics[0];
    EXPECT_EQ(d.file, "test.lsys");
    EXPECT_EQ(d.line, 3u);
    // Steps 1 and 2 count x down to 0; step 3 takes sqrt(-1).
    EXPECT_NE(d.message.find("step 3"), std::string::npos) << d.message;
    EXPECT_NE(d.message.find("NaN"), std::string::npos) << d.message;
}

TEST(DeriveErrors, ModuleLimitStopsBeforeAllocating) {
    Result<Grammar> g = parseGrammarString("axiom: F\nF --> FF\n", "test.lsys");
    ASSERT_TRUE(g.ok());
    DeriveOptions o;
    o.maxModules = 1000;
    Result<Derivation> d = Derivation::begin(*g.value, o);
    ASSERT_TRUE(d.ok());
    for (int i = 0; i < 9; ++i) ASSERT_TRUE(d.value->step().empty());  // 512 modules
    ASSERT_EQ(d.value->string().size(), 512u);
    std::vector<Diagnostic> e = d.value->step();
    ASSERT_EQ(e.size(), 1u);
    EXPECT_NE(e[0].message.find("step 10"), std::string::npos) << e[0].message;
    EXPECT_NE(e[0].message.find("1024 modules, more than the limit of 1000"), std::string::npos)
        << e[0].message;
    EXPECT_EQ(d.value->string().size(), 512u);  // unchanged
    EXPECT_EQ(d.value->stepsDone(), 9);
}

TEST(DeriveErrors, MemoryLimitStopsBeforeAllocating) {
    Result<Grammar> g = parseGrammarString("axiom: A(1)\nA(x) --> A(x)A(x)\n", "test.lsys");
    ASSERT_TRUE(g.ok());
    DeriveOptions o;
    o.maxBytes = 1 << 20;  // 1 MiB: 16 bytes a module here, so about 65 000 modules
    o.steps = 20;
    Result<LString> r = derive(*g.value, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.diagnostics[0].message.find("memory limit"), std::string::npos)
        << r.diagnostics[0].message;
}

TEST(DeriveErrors, EndlessLoopInABlockIsStopped) {
    Result<Grammar> g = parseGrammarString(
        "axiom: A(1)\nA(x) : { y = 0; while (1) { y = y + 1; } } * --> A(y)\n", "test.lsys");
    ASSERT_TRUE(g.ok());
    DeriveOptions o;
    o.steps = 1;
    Result<LString> r = derive(*g.value, o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.diagnostics[0].message.find("loop"), std::string::npos);
    EXPECT_EQ(r.diagnostics[0].line, 2u);
}

}  // namespace
}  // namespace sylva::lsys
