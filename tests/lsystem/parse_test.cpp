// The grammar language: statements, comments, macros, modules, productions and sections.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "lsystem/derive.h"
#include "lsystem/parse.h"
#include "lsystem/text.h"

namespace sylva::lsys {
namespace {

Grammar parseOk(const std::string& text) {
    Result<Grammar> r = parseGrammarString(text, "test.lsys");
    std::string all;
    for (const Diagnostic& d : r.diagnostics) all += formatDiagnostic(d);
    EXPECT_TRUE(r.ok()) << all;
    return r.ok() ? std::move(*r.value) : Grammar{};
}

// Derives `steps` steps and returns the string as text.
std::string expand(const std::string& text, int steps) {
    Result<Grammar> g = parseGrammarString(text, "test.lsys");
    std::string all;
    for (const Diagnostic& d : g.diagnostics) all += formatDiagnostic(d);
    if (!g.ok()) return "PARSE ERROR: " + all;
    DeriveOptions o;
    o.steps = steps;
    Result<LString> s = derive(*g.value, o);
    if (!s.ok()) return "DERIVE ERROR: " + s.diagnostics[0].message;
    return toText(*s.value, *g.value);
}

TEST(Parse, HeaderStatementsWithEitherCaseFirstLetter) {
    Grammar g = parseOk(
        "Lsystem: 7\n"
        "Seed: 42\n"
        "Derivation length: 3\n"
        "Axiom: F\n"
        "F --> FF\n"
        "Endlsystem\n");
    EXPECT_EQ(g.label, "7");
    EXPECT_EQ(g.seed, 42u);
    EXPECT_EQ(g.derivationLength, 3);
    EXPECT_EQ(g.productions.productions.size(), 1u);
}

TEST(Parse, OnlyTheFirstLetterMayChangeCase) {
    Result<Grammar> r = parseGrammarString("AXIOM: F\n", "test.lsys");
    EXPECT_FALSE(r.ok());
}

TEST(Parse, DerivationLengthIsAnExpression) {
    Grammar g = parseOk("#define N 4\nderivation length: 2*N+1\naxiom: F\n");
    EXPECT_EQ(g.derivationLength, 9);
}

TEST(Parse, CommentsBlockAndLine) {
    EXPECT_EQ(expand("/* a comment\n spanning lines */ axiom: F // the axiom\n"
                     "F --> F+F /* inline */ // trailing\n//\n",
                     1),
              "F+F");
}

TEST(Parse, DoubleSlashWithoutSpaceIsTwoRollModules) {
    EXPECT_EQ(expand("axiom: F//F\n", 0), "F//F");
    Grammar g = parseOk("axiom: F//F\n");
    EXPECT_EQ(g.axiom.size(), 4u);
}

TEST(Parse, ObjectAndFunctionLikeMacros) {
    EXPECT_EQ(expand("#define N 5\n#define br(o,i) (100*i/(N-1))\n"
                     "axiom: A(br(0,2))B(N)\n",
                     0),
              "A(50)B(5)");
    // Arguments are expanded before substitution; macros rescan their result.
    EXPECT_EQ(expand("#define TWO 2\n#define SQ(x) ((x)*(x))\n#define FOUR SQ(TWO)\n"
                     "axiom: A(FOUR, SQ(TWO+1))\n",
                     0),
              "A(4,9)");
    // Identifiers are whole tokens: FA is not the macro A.
    EXPECT_EQ(expand("#define A 3\nmodule: FA\naxiom: FA(1)\n", 0), "FA(1)");
}

TEST(Parse, MacrosMayExpandToModules) {
    EXPECT_EQ(expand("#define LEAF [+F]\naxiom: A\nA --> F LEAF A\n", 1), "F[+F]A");
}

TEST(Parse, IfdefSelectsLines) {
    EXPECT_EQ(expand("#define BIG\n#ifdef BIG\naxiom: A\n#else\naxiom: B\n#endif\n", 0), "A");
    EXPECT_EQ(expand("#ifndef BIG\naxiom: C\n#endif\n", 0), "C");
}

TEST(Parse, LineContinuation) {
    EXPECT_EQ(expand("axiom: F\nF --> F\\\n+F\\\n-F\n", 1), "F+F-F");
    EXPECT_EQ(expand("#define LONG 1 + \\\n 2\naxiom: A(LONG)\n", 0), "A(3)");
}

TEST(Parse, ArrowsStarAndEmptySuccessor) {
    EXPECT_EQ(expand("axiom: ABC\nA -> X\nB --> *\nC : * --> Y\n", 1), "XY");
}

TEST(Parse, ModulesAndParameters) {
    Grammar g = parseOk("axiom: A(1, 2.5) B [ +(25.7) F(1.5e1) ] @Di(2) @D(3) ?P(0,0,0) ~l(2)\n");
    EXPECT_EQ(toText(g.axiom, g), "A(1,2.5)B[+(25.7)F(15)]@Di(2)@D(3)?P(0,0,0)~l(2)");
    ASSERT_EQ(g.axiom.size(), 10u);
    EXPECT_EQ(g.symbols[g.axiom.sym[6]], "@Di");
    EXPECT_EQ(g.symbols[g.axiom.sym[7]], "@D");
    EXPECT_EQ(g.symbols[g.axiom.sym[8]], "?P");
    EXPECT_EQ(g.symbols[g.axiom.sym[9]], "~l");
    EXPECT_TRUE(g.hasQueryModules);
}

TEST(Parse, AtModulesMatchLongestFirst) {
    Grammar g = parseOk("axiom: @Gs@Gc(2)@Ge(4)@Dd@D(1)\n");
    ASSERT_EQ(g.axiom.size(), 5u);
    EXPECT_EQ(g.symbols[g.axiom.sym[0]], "@Gs");
    EXPECT_EQ(g.symbols[g.axiom.sym[3]], "@Dd");
    EXPECT_EQ(g.symbols[g.axiom.sym[4]], "@D");
}

TEST(Parse, DeclaredMultiCharacterModules) {
    Grammar g = parseOk("module: Apex Internode\naxiom: Apex(1)\nApex(x) --> InternodeApex(x+1)\n");
    ASSERT_EQ(g.axiom.size(), 1u);
    EXPECT_EQ(g.symbols[g.axiom.sym[0]], "Apex");
    EXPECT_EQ(expand("module: Apex Internode\naxiom: Apex(1)\nApex(x) --> InternodeApex(x+1)\n", 2),
              "InternodeInternodeApex(3)");
}

TEST(Parse, ContextsConditionAndProbability) {
    Grammar g = parseOk("axiom: A(1)B(2)C\nA(x) < B(y) > C : x < y --> D(x+y) : 30\n");
    ASSERT_EQ(g.productions.productions.size(), 1u);
    const Production& p = g.productions.productions[0];
    ASSERT_EQ(p.left.size(), 1u);
    ASSERT_EQ(p.right.size(), 1u);
    EXPECT_EQ(g.symbols[p.left[0].sym], "A");
    EXPECT_EQ(p.left[0].arity, 1u);
    EXPECT_EQ(g.symbols[p.pred.sym], "B");
    EXPECT_EQ(g.symbols[p.right[0].sym], "C");
    EXPECT_TRUE(p.cond.present());
    EXPECT_EQ(p.probability, 30.0);
    EXPECT_EQ(p.loc.line, 2u);
    EXPECT_EQ(p.loc.col, 1u);
}

TEST(Parse, TernaryInsideParametersDoesNotEndTheSuccessor) {
    EXPECT_EQ(expand("axiom: A(2)\nA(x) --> B(x > 1 ? 10 : 20, 3) : 50\n", 1), "B(10,3)");
}

TEST(Parse, StatementBlocksBeforeAndAfterTheCondition) {
    EXPECT_EQ(expand("axiom: A(8)A(30)\nA(y) : { x=y/2; } x<10 { z=x+1; } --> B(x,z)\n", 1),
              "B(4,5)A(30)");
}

TEST(Parse, BlockSpanningLines) {
    // As vlab models write them: the braces, not a backslash, continue the statement.
    EXPECT_EQ(expand("axiom: L(4)\n"
                     "L(t) : 1 {len = t*2;\n"
                     "          wid = t/2;}\n"
                     "   --> ~l(wid,len)\n",
                     1),
              "~l(2,8)");
}

TEST(Parse, ControlBlocksDefineGlobals) {
    Grammar g = parseOk(
        "Start: { i = 0; k = 10; }\n"
        "EndEach: { i = i + 1; }\n"
        "axiom: A\n"
        "A --> B(i, k)A\n");
    EXPECT_EQ(g.globals.size(), 2u);
    EXPECT_EQ(expand("Start: { i = 0; }\nEndEach: { i = i + 1; }\naxiom: A\nA --> B(i)A\n", 3),
              "B(0)B(1)B(2)A");
}

TEST(Parse, TurtleDefaults) {
    Grammar g = parseOk(
        "angle factor: 8\n"
        "initial line width: 2 shaded\n"
        "line width increment: 0.5\n"
        "initial color: 3 4\n"
        "color increment: 2\n"
        "initial scale: 1.5\n"
        "scale multiplier: 0.9\n"
        "tropism direction: 0,-1,0\n"
        "elasticity: 0.22\n"
        "axiom: F\n");
    EXPECT_DOUBLE_EQ(*g.turtle.angleIncrement, 45.0);
    EXPECT_DOUBLE_EQ(*g.turtle.initialLineWidth, 2.0);
    EXPECT_DOUBLE_EQ(*g.turtle.lineWidthIncrement, 0.5);
    EXPECT_DOUBLE_EQ(*g.turtle.initialColor, 3.0);
    EXPECT_DOUBLE_EQ(*g.turtle.colorIncrement, 2.0);
    EXPECT_DOUBLE_EQ(*g.turtle.initialScale, 1.5);
    EXPECT_DOUBLE_EQ(*g.turtle.scaleMultiplier, 0.9);
    ASSERT_TRUE(g.turtle.tropismDirection.has_value());
    EXPECT_EQ((*g.turtle.tropismDirection)[1], -1.0);
    EXPECT_DOUBLE_EQ(*g.turtle.elasticity, 0.22);
    Grammar w = parseOk("line width scale: 0.02\naxiom: F\n");
    EXPECT_DOUBLE_EQ(*w.turtle.lineWidthScale, 0.02);
    EXPECT_FALSE(parseGrammarString("line width scale: 0\naxiom: F\n").ok());
    Grammar h = parseOk("angle increment: 25.7\naxiom: F\n");
    EXPECT_DOUBLE_EQ(*h.turtle.angleIncrement, 25.7);
}

TEST(Parse, IgnoreAndConsiderLists) {
    Grammar g = parseOk("ignore: + - F\naxiom: F+-AB\n");
    EXPECT_EQ(g.contextSkip[g.symbolId("+")], 1);
    EXPECT_EQ(g.contextSkip[g.symbolId("-")], 1);
    EXPECT_EQ(g.contextSkip[g.symbolId("F")], 1);
    EXPECT_EQ(g.contextSkip[g.symbolId("A")], 0);
    Grammar h = parseOk("consider: AB\naxiom: F+AB\n");  // written together, as cpfg allows
    EXPECT_EQ(h.contextSkip[h.symbolId("F")], 1);
    EXPECT_EQ(h.contextSkip[h.symbolId("A")], 0);
    EXPECT_EQ(h.contextSkip[h.symbolId("B")], 0);
    EXPECT_EQ(h.contextSkip[kSymPush], 0);
}

TEST(Parse, DecompositionAndHomomorphismSections) {
    Grammar g = parseOk(
        "axiom: A\n"
        "A --> AB\n"
        "decomposition\n"
        "maximum depth: 3\n"
        "B --> CD\n"
        "homomorphism: warnings\n"
        "seed: 9\n"
        "maximum depth: 2\n"
        "C --> F\n"
        "endlsystem\n");
    EXPECT_EQ(g.productions.productions.size(), 1u);
    EXPECT_EQ(g.decomposition.productions.size(), 1u);
    EXPECT_EQ(g.decomposition.maxDepth, 3u);
    EXPECT_EQ(g.homomorphism.productions.size(), 1u);
    EXPECT_EQ(g.homomorphism.maxDepth, 2u);
    EXPECT_EQ(g.homomorphism.seed, 9u);
    EXPECT_TRUE(g.homomorphism.warnings);
    EXPECT_FALSE(g.seed.has_value());
}

TEST(Parse, IncludeIsRelativeToTheIncludingFile) {
    auto dir = std::filesystem::temp_directory_path() /
               ("sylva_parse_include_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir / "sub");
    std::ofstream(dir / "main.lsys") << "#include \"sub/rules.lsys\"\naxiom: A\n";
    std::ofstream(dir / "sub" / "rules.lsys") << "#include \"more.lsys\"\nA --> B\n";
    std::ofstream(dir / "sub" / "more.lsys") << "#define X 3\nB --> C(X)\n";
    Result<Grammar> r = parseGrammarFile(dir / "main.lsys");
    ASSERT_TRUE(r.ok()) << (r.diagnostics.empty() ? "" : formatDiagnostic(r.diagnostics[0]));
    EXPECT_EQ(r.value->productions.productions.size(), 2u);
    EXPECT_EQ(r.value->files.size(), 3u);
    std::filesystem::remove_all(dir);
}

TEST(Parse, ProductionsContinueOnIndentedLines) {
    // vlab models write long successors over several indented lines; a blank line ends them.
    EXPECT_EQ(expand("axiom: A(1)\n"
                     "A(t) : t > 0 -->\n"
                     "\tI(t) [ J(t) ]\n"
                     "\t[B(1,t)] A(t-1)\n"
                     "\n"
                     "B(d,t) --> C\n",
                     1),
              "I(1)[J(1)][B(1,1)]A(0)");
    // An indented production with an arrow of its own is a new production.
    EXPECT_EQ(expand("axiom: AB\n    A --> X\n    B --> Y\n", 1), "XY");
    // Before its arrow, any indented line continues the production (the condition here).
    EXPECT_EQ(expand("axiom: A(2,5)\n"
                     "A(x,m) : {r = x/m;}\n"
                     "\t\tx < m -->\n"
                     "\tF(r)A(x+1,m)\n",
                     1),
              "F(0.4)A(3,5)");
    // The axiom too.
    EXPECT_EQ(expand("axiom: F\n\t+F\nF --> G\n", 0), "F+F");
}

TEST(Parse, SpacesBeforeParametersAndCommaModule) {
    Grammar g = parseOk("axiom: \\ (90) F ,(2);,\n");
    EXPECT_EQ(toText(g.axiom, g), "\\(90)F,(2);,");
}

}  // namespace
}  // namespace sylva::lsys
