/* SPDX-License-Identifier: GPL-3.0-or-later */
/* test_genome_file.c - the genome text format: exact round trip, and one
 * clear line (file:line: expected ..., found ...) for each malformed input. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "common/genome_file.h"

static void make_genome(Genome *g)
{
    genome_init(g);
    assert_int_equal(genome_make_io(g, 3, 2, 1, ACT_SIGNED_SIGMOID), 0);
    g->id = -12345678901234LL;
    assert_true(genome_add_node(g, 7, NODE_HIDDEN, ACT_SIGMOID) >= 0);
    assert_true(genome_add_node(g, 9, NODE_HIDDEN, ACT_LINEAR) >= 0);
    /* weights that a %.6g writer would not bring back exactly */
    assert_true(genome_add_conn(g, 1, 0, 3, 0.1, 1) >= 0);
    assert_true(genome_add_conn(g, 4, 1, 7, -1.0 / 3.0, 1) >= 0);
    assert_true(genome_add_conn(g, 5, 7, 9, 1e-300, 0) >= 0);
    assert_true(genome_add_conn(g, 9, 9, 4, -123456.789012345678, 1) >= 0);
    assert_true(genome_add_conn(g, 12, 2, 4, 4.9406564584124654e-324, 1) >= 0);
}

static void test_genome_file_round_trip_exact(void **state)
{
    (void)state;
    Genome g, h;
    make_genome(&g);
    genome_init(&h);
    char path[] = "/tmp/mm_test_genome_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    Status st;
    st_clear(&st);
    assert_int_equal(genome_file_write(path, &g, &st), 0);
    assert_int_equal(genome_file_read(path, &h, &st), 0);
    unlink(path);
    assert_true(h.id == g.id);
    assert_int_equal(h.n_inputs, 3);
    assert_int_equal(h.n_outputs, 2);
    assert_int_equal(h.n_nodes, g.n_nodes);
    assert_int_equal(h.n_conns, g.n_conns);
    for (int i = 0; i < g.n_nodes; i++) {
        assert_int_equal(h.nodes[i].id, g.nodes[i].id);
        assert_int_equal(h.nodes[i].kind, g.nodes[i].kind);
        assert_int_equal(h.nodes[i].act, g.nodes[i].act);
    }
    for (int i = 0; i < g.n_conns; i++) {
        assert_true(h.conns[i].innov == g.conns[i].innov);
        assert_int_equal(h.conns[i].in, g.conns[i].in);
        assert_int_equal(h.conns[i].out, g.conns[i].out);
        assert_memory_equal(&h.conns[i].weight, &g.conns[i].weight, sizeof(double));
        assert_int_equal(h.conns[i].enabled, g.conns[i].enabled);
    }
    genome_free(&g);
    genome_free(&h);
}

static const char *GOOD = "metamorph-genome 1\n"
                          "# a comment\n"
                          "id 3\n"
                          "inputs 2\n"
                          "outputs 1\n"
                          "node 0 bias linear\n"
                          "node 1 input linear\n"
                          "node 2 output signed_sigmoid   # trailing comment\n"
                          "node 5 hidden sigmoid\n"
                          "conn 1 0 5 0.5 1\n"
                          "conn 2 5 2 -2 1\n"
                          "end\n";

/* Replaces the first occurrence of `from` in GOOD by `to`, parses, and
 * checks the code and that the message holds `want`. */
static void expect_bad(const char *from, const char *to, int code, const char *want)
{
    char text[2048];
    const char *at = strstr(GOOD, from);
    assert_non_null(at);
    snprintf(text, sizeof text, "%.*s%s%s", (int)(at - GOOD), GOOD, to, at + strlen(from));
    Genome g;
    genome_init(&g);
    Status st;
    st_clear(&st);
    assert_int_equal(genome_file_parse(text, "g.txt", &g, &st), code);
    if (!strstr(st.msg, want))
        fail_msg("message '%s' lacks '%s'", st.msg, want);
    assert_int_equal(g.n_nodes, 0); /* left empty */
}

static void test_genome_file_good_text_parses(void **state)
{
    (void)state;
    Genome g;
    genome_init(&g);
    Status st;
    st_clear(&st);
    assert_int_equal(genome_file_parse(GOOD, "g.txt", &g, &st), 0);
    assert_int_equal(g.n_nodes, 4);
    assert_int_equal(g.n_conns, 2);
    assert_int_equal(g.nodes[0].kind, NODE_BIAS);
    assert_true(g.conns[1].weight == -2.0);
    genome_free(&g);
}

static void test_genome_file_bad_text_one_line(void **state)
{
    (void)state;
    expect_bad("metamorph-genome 1", "metamorph-genome 2", ST_FORMAT, "g.txt:1: expected format version");
    expect_bad("metamorph-genome 1", "genome 1", ST_FORMAT, "g.txt:1: expected 'metamorph-genome' record");
    expect_bad("id 3", "id x3", ST_FORMAT, "g.txt:3: expected genome id");
    expect_bad("inputs 2", "inputs 0", ST_FORMAT, "g.txt:4: expected input count");
    expect_bad("node 1 input linear", "node 1 imput linear", ST_FORMAT,
               "g.txt:7: expected node kind input|bias|hidden|output, found imput");
    expect_bad("node 1 input linear", "node 1 output linear", ST_FORMAT,
               "g.txt:7: expected node 1 to be an input or bias");
    expect_bad("node 5 hidden sigmoid", "node 1 hidden sigmoid", ST_FORMAT, "unique node ids");
    expect_bad("node 5 hidden sigmoid", "node 5 hidden tanh", ST_FORMAT, "expected activation");
    expect_bad("conn 1 0 5 0.5 1", "conn 1 0 5 nan 1", ST_FORMAT, "g.txt:10: expected a finite weight, found nan");
    expect_bad("conn 1 0 5 0.5 1", "conn 1 0 5 0.5", ST_FORMAT, "g.txt:10: expected 'conn INNOV IN OUT WEIGHT ENABLED', found 5 fields");
    expect_bad("conn 1 0 5 0.5 1", "conn 1 0 6 0.5 1", ST_FORMAT, "the target to be a declared node id, found 6");
    expect_bad("conn 1 0 5 0.5 1", "conn 1 5 1 0.5 1", ST_FORMAT, "a target that is not an input");
    expect_bad("conn 2 5 2 -2 1", "conn 1 5 2 -2 1", ST_FORMAT, "g.txt:11: expected innovations strictly increasing");
    expect_bad("conn 1 0 5 0.5 1", "conn 1 0 5 0.5 2", ST_FORMAT, "enabled flag");
    expect_bad("conn 2 5 2 -2 1", "conn 2 5 2 -2 1\nconn 3 5 5 1 1", ST_FORMAT, "a cycle");
    expect_bad("conn 2 5 2 -2 1\nend\n", "conn 2 5 2 -2 1\n", ST_FORMAT,
               "g.txt:11: expected an 'end' record, found the end of the file (truncated?)");
    expect_bad("end\n", "end\nnode 6 hidden linear\n", ST_FORMAT, "nothing after 'end'");
    expect_bad("node 2 output signed_sigmoid", "bogus 2", ST_FORMAT,
               "g.txt:8: expected a 'node', 'conn' or 'end' record, found bogus");
    expect_bad("node 2 output signed_sigmoid", "node 2 hidden sigmoid", ST_FORMAT,
               "g.txt:8: expected node 2 to be an output, found hidden");
    expect_bad("node 5 hidden sigmoid\n", "", ST_FORMAT, "the target to be a declared node id, found 5");
    expect_bad("node 2 output signed_sigmoid   # trailing comment\nnode 5 hidden sigmoid\n", "",
               ST_FORMAT, "g.txt:8: expected 3 input and output nodes, found 2 nodes before 'conn'");
    expect_bad("conn 1 0 5 0.5 1", "wire 1", ST_FORMAT, "a 'node', 'conn' or 'end' record, found wire");
    /* a cycle through a disabled link is fine */
    Genome g;
    genome_init(&g);
    Status st;
    char text[1024];
    snprintf(text, sizeof text, "%s", GOOD);
    char *end = strstr(text, "end\n");
    snprintf(end, 64, "conn 3 5 5 1 0\nend\n");
    assert_int_equal(genome_file_parse(text, "g.txt", &g, &st), 0);
    genome_free(&g);
}

static void test_genome_file_missing_file_io(void **state)
{
    (void)state;
    Genome g;
    genome_init(&g);
    Status st;
    st_clear(&st);
    assert_int_equal(genome_file_read("/nonexistent/dir/g.txt", &g, &st), ST_IO);
    assert_true(strstr(st.msg, "/nonexistent/dir/g.txt: cannot open") != NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_genome_file_round_trip_exact),
        cmocka_unit_test(test_genome_file_good_text_parses),
        cmocka_unit_test(test_genome_file_bad_text_one_line),
        cmocka_unit_test(test_genome_file_missing_file_io),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
