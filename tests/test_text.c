/* Text output shared by the writers (src/io/text.c): JSON string literals
 * and round-trip decimals. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/uwmp_test.h"
#include "uwmp/text.h"

/* uwmp_json_string(s) into a NUL-terminated heap buffer. */
static char *json(const char *s)
{
    char *text = NULL;
    size_t len = 0;
    FILE *out = open_memstream(&text, &len);
    assert_non_null(out);
    uwmp_json_string(out, s);
    fclose(out);
    return text;
}

/* A JSON string literal decoded (RFC 8259 §7): the quotes, then unescaped
 * characters >= 0x20 other than '"' and '\\', or escapes; \u only below
 * 0x100 here (the writer's bytes). Returns false on anything JSON forbids,
 * e.g. a raw control character. */
static bool json_decode(const char *lit, char *out, size_t size)
{
    size_t n = 0;
    if (*lit++ != '"')
        return false;
    for (; *lit != '"'; lit++) {
        unsigned char c = (unsigned char)*lit;
        if (c == '\0' || c < 0x20 || n + 1 >= size)
            return false;
        if (c == '\\') {
            lit++;
            switch (*lit) {
            case '"': c = '"'; break;
            case '\\': c = '\\'; break;
            case '/': c = '/'; break;
            case 'b': c = '\b'; break;
            case 'f': c = '\f'; break;
            case 'n': c = '\n'; break;
            case 'r': c = '\r'; break;
            case 't': c = '\t'; break;
            case 'u': {
                char hex[5] = {0};
                memcpy(hex, lit + 1, 4);
                char *end;
                const long v = strtol(hex, &end, 16);
                if (end != hex + 4 || v <= 0 || v > 0xff)
                    return false;
                c = (unsigned char)v;
                lit += 4;
                break;
            }
            default: return false;
            }
        }
        out[n++] = (char)c;
    }
    if (lit[1] != '\0')
        return false; /* nothing after the closing quote */
    out[n] = '\0';
    return true;
}

/* Each byte 1..255 alone: a control character (< 0x20) is written as
 * \u00XX, '"' and '\\' with a backslash, every other byte as itself, the
 * space (0x20) and DEL (0x7f) included: they are not control characters in
 * JSON. Fails if a space or any printable byte is escaped, or a control
 * character is written raw. */
static void test_json_escapes_exactly_what_json_requires(void **state)
{
    (void)state;
    for (int b = 1; b < 256; b++) {
        const char s[2] = {(char)b, '\0'};
        char *got = json(s);
        char want[16];
        if (b == '"' || b == '\\')
            snprintf(want, sizeof want, "\"\\%c\"", b);
        else if (b < 0x20)
            snprintf(want, sizeof want, "\"\\u%04x\"", b);
        else
            snprintf(want, sizeof want, "\"%c\"", b);
        if (strcmp(got, want) != 0)
            fail_msg("byte 0x%02x: written as '%s', expected '%s'", b, got, want);
        free(got);
    }
}

/* Whole strings decode back to themselves, and spaces stay spaces. Fails
 * if the literal is not valid JSON or does not give back the input. */
static void test_json_round_trip(void **state)
{
    (void)state;
    const char *cases[] = {
        "",
        "plain",
        "two words and  a double space",
        " leading and trailing ",
        "start_mm: (1, 2, 3) mm is outside bounds_mm on x",
        "quote \" backslash \\ slash /",
        "tab\there, newline\nthere, cr\r, bell\a, esc\x1b, unit sep\x1f",
        "utf-8 \xc3\xa9\xe2\x82\xac, del \x7f",
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *got = json(cases[i]);
        char back[256];
        if (!json_decode(got, back, sizeof back))
            fail_msg("case %zu: '%s' is not a JSON string literal", i, got);
        assert_string_equal(back, cases[i]);
        free(got);
    }
    char *sp = json("a b");
    assert_string_equal(sp, "\"a b\"");
    free(sp);
}

/* uwmp_format_double: the decimal reads back as exactly v, and it is the
 * first of %.15g, %.16g, %.17g that does; values with a short decimal
 * print as that decimal, never in exponent form; non-finite values are
 * JSON's null. Fails if a value is rounded or carries needless digits. */
static void test_format_double_round_trips_shortest(void **state)
{
    (void)state;
    const double v[] = {0.0,
                        -0.0,
                        1.0,
                        -1.5,
                        0.1,
                        0.30000000000000004,
                        1e-7,
                        123.456,
                        1e300,
                        -2.2250738585072014e-308,
                        5e-324,
                        3.141592653589793,
                        9007199254740993.0,
                        60000.001,
                        10.0,
                        -1000.0,
                        1200.0,
                        50.0};
    char buf[UWMP_NUMBER_CHARS];
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        const char *s = uwmp_format_double(v[i], buf);
        assert_ptr_equal(s, buf);
        assert_true(memcmp(&(double){strtod(s, NULL)}, &v[i], sizeof v[i]) == 0); /* bit for bit */
        for (int p = 15; p <= 17; p++) { /* 17 digits always round-trip */
            char shorter[UWMP_NUMBER_CHARS];
            snprintf(shorter, sizeof shorter, "%.*g", p, v[i]);
            if (strtod(shorter, NULL) == v[i]) {
                assert_string_equal(s, shorter); /* the first precision that round-trips */
                break;
            }
        }
    }
    const struct {
        double v;
        const char *text;
    } plain[] = {{10.0, "10"}, {-1000.0, "-1000"},   {1200.0, "1200"}, {50.0, "50"},  {0.1, "0.1"},
                 {0.5, "0.5"}, {100000.0, "100000"}, {1025.0, "1025"}, {0.05, "0.05"}};
    for (size_t i = 0; i < sizeof plain / sizeof plain[0]; i++)
        assert_string_equal(uwmp_format_double(plain[i].v, buf), plain[i].text);
    assert_string_equal(uwmp_format_double(NAN, buf), "null");
    assert_string_equal(uwmp_format_double(INFINITY, buf), "null");
    assert_string_equal(uwmp_format_double(-INFINITY, buf), "null");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_json_escapes_exactly_what_json_requires),
        cmocka_unit_test(test_json_round_trip),
        cmocka_unit_test(test_format_double_round_trips_shortest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
