/* libFuzzer: each LCM message type's decode and validate through the
 * bridge (src/lcm/bridge.h). The first byte picks the entry point:
 *   0 scene_t bytes      -> uwmp_bridge_scene_decode (precheck, LCM decode, validate)
 *   1 plan_request_t     -> uwmp_bridge_request_decode (+ check_scene against Table I)
 *   2 joint_state_t      -> uwmp_bridge_joint_state_decode
 *   3 plan_request_t     -> uwmp_bridge_request_peek
 *   4 raw plan_request_t struct fields -> uwmp_bridge_request_from_msg, and
 *     when it validates: to_msg, encode, decode must validate again
 *   5 raw scene_t fields, up to 8 boxes and 8 cubes -> uwmp_bridge_scene_from_msg,
 *     and when it validates: to_msg, encode, decode must validate again
 * Nothing may crash, leak (LeakSanitizer) or trip UBSan; a fault is always
 * named. `FUZZ_WRITE_SEEDS=DIR fuzz_bridge` writes seeds made from
 * tools/scenes/table1.problem into DIR and exits. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bridge.h"
#include "uwmp/problem_io.h"

#define DEFAULT_DEADLINE_US 50000

static uwmp_problem_t table1;
static bool have_table1;
static uwmp_scene_t scene_out, scene_in;
static uwmp_request_t request_out;
static uint8_t enc[1 << 22];
static uwmp_lcm_box_t boxes[UWMP_MAX_SCENE_BOXES];
static int32_t *rows[UWMP_MAX_SCENE_CUBES];

static void check_fault(uwmp_err_t e, const uwmp_fault_t *f)
{
    if (e == UWMP_OK)
        return;
    if (e >= UWMP_ERR_COUNT_ || f->err != e || f->field[0] == 0) {
        fprintf(stderr, "fault without a field: err %d/%d field '%s' message '%s'\n", (int)e,
                (int)f->err, f->field, f->message);
        abort();
    }
    char buf[512];
    uwmp_bridge_fault_format(f, buf, sizeof buf);
}

static void write_seed(const char *dir, const char *name, uint8_t sel, const void *p, size_t n)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f)
        return;
    fputc(sel, f);
    fwrite(p, 1, n, f);
    fclose(f);
}

/* Layout of selector 5. */
typedef struct {
    double cube_mm, bounds_min_mm[3], bounds_max_mm[3], base_pose[6], current_mps[3], fluid_density;
    uint8_t num_boxes, num_cubes;
} raw_scene_t;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    uwmp_parse_error_t err;
    have_table1 = uwmp_problem_load("tools/scenes/table1.problem", &table1, &err) == 0;
    const char *dir = getenv("FUZZ_WRITE_SEEDS");
    if (!dir)
        return 0;
    if (!have_table1) {
        fprintf(stderr, "fuzz_bridge: cannot read tools/scenes/table1.problem (run from the repository "
                        "root)\n");
        exit(1);
    }
    uwmp_lcm_scene_t sm;
    uwmp_bridge_scene_to_msg(&table1.scene, 7, 1, boxes, rows, &sm);
    int n = uwmp_lcm_scene_t_encode(enc, 0, (int)sizeof enc, &sm);
    write_seed(dir, "scene-table1", 0, enc, (size_t)n);
    uwmp_lcm_plan_request_t rm;
    const uwmp_bridge_ids_t ids = {1, 42, 7};
    uwmp_bridge_request_to_msg(&table1.request, &ids, &rm);
    n = uwmp_lcm_plan_request_t_encode(enc, 0, (int)sizeof enc, &rm);
    write_seed(dir, "request-table1", 1, enc, (size_t)n);
    write_seed(dir, "peek-table1", 3, enc, (size_t)n);
    write_seed(dir, "rawrequest-table1", 4, &rm, sizeof rm);
    uwmp_lcm_joint_state_t js = {1, {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7}};
    n = uwmp_lcm_joint_state_t_encode(enc, 0, (int)sizeof enc, &js);
    write_seed(dir, "joints", 2, enc, (size_t)n);
    raw_scene_t rs;
    memset(&rs, 0, sizeof rs);
    rs.cube_mm = table1.scene.cube_mm;
    memcpy(rs.bounds_min_mm, table1.scene.bounds_min_mm, sizeof rs.bounds_min_mm);
    memcpy(rs.bounds_max_mm, table1.scene.bounds_max_mm, sizeof rs.bounds_max_mm);
    rs.fluid_density = table1.scene.fluid_density;
    rs.num_boxes = 2;
    rs.num_cubes = 1;
    uint8_t raw[sizeof rs + 2 * sizeof(uwmp_lcm_box_t) + 12];
    memcpy(raw, &rs, sizeof rs);
    memcpy(raw + sizeof rs, table1.scene.boxes, 2 * sizeof(uwmp_lcm_box_t));
    const int32_t cube[3] = {10, 10, 10};
    memcpy(raw + sizeof rs + 2 * sizeof(uwmp_lcm_box_t), cube, sizeof cube);
    write_seed(dir, "rawscene-table1", 5, raw, sizeof raw);
    exit(0);
}

static void roundtrip_request(void)
{
    uwmp_lcm_plan_request_t m;
    const uwmp_bridge_ids_t ids = {1, 2, 3};
    uwmp_bridge_request_to_msg(&request_out, &ids, &m);
    const int n = uwmp_lcm_plan_request_t_encode(enc, 0, (int)sizeof enc, &m);
    if (n <= 0)
        abort();
    uwmp_request_t again;
    uwmp_bridge_ids_t ids2;
    bool have = false;
    uwmp_fault_t f;
    const uwmp_err_t e = uwmp_bridge_request_decode(enc, (size_t)n, DEFAULT_DEADLINE_US, &again, &ids2,
                                                    &have, &f);
    if (e != UWMP_OK || !have || ids2.request_id != 2) {
        fprintf(stderr, "a valid request does not survive encode/decode: %s: %s\n", f.field, f.message);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    const uint8_t sel = data[0] % 6;
    data++;
    size--;
    uwmp_fault_t f;
    memset(&f, 0, sizeof f);
    switch (sel) {
    case 0: {
        int32_t id = -1;
        const uwmp_err_t e = uwmp_bridge_scene_decode(data, size, &scene_out, &id, &f);
        check_fault(e, &f);
        break;
    }
    case 1: {
        uwmp_bridge_ids_t ids;
        bool have = false;
        const uwmp_err_t e = uwmp_bridge_request_decode(data, size, DEFAULT_DEADLINE_US, &request_out,
                                                        &ids, &have, &f);
        check_fault(e, &f);
        if (e == UWMP_OK && have_table1) {
            const uwmp_err_t e2 = uwmp_bridge_request_check_scene(&request_out, &table1.scene, &f);
            check_fault(e2, &f);
        }
        break;
    }
    case 2: {
        uwmp_lcm_joint_state_t js;
        const uwmp_err_t e = uwmp_bridge_joint_state_decode(data, size, &js, &f);
        check_fault(e, &f);
        break;
    }
    case 3: {
        uwmp_bridge_ids_t ids;
        (void)uwmp_bridge_request_peek(data, size, &ids);
        break;
    }
    case 4: {
        uwmp_lcm_plan_request_t m;
        memset(&m, 0, sizeof m);
        memcpy(&m, data, size < sizeof m ? size : sizeof m);
        const uwmp_err_t e = uwmp_bridge_request_from_msg(&m, DEFAULT_DEADLINE_US, &request_out, &f);
        check_fault(e, &f);
        if (e == UWMP_OK)
            roundtrip_request();
        break;
    }
    case 5: {
        raw_scene_t rs;
        if (size < sizeof rs)
            return 0;
        memcpy(&rs, data, sizeof rs);
        data += sizeof rs;
        size -= sizeof rs;
        uwmp_lcm_scene_t m;
        memset(&m, 0, sizeof m);
        m.scene_id = 9;
        m.cube_mm = rs.cube_mm;
        memcpy(m.bounds_min_mm, rs.bounds_min_mm, sizeof m.bounds_min_mm);
        memcpy(m.bounds_max_mm, rs.bounds_max_mm, sizeof m.bounds_max_mm);
        memcpy(m.base_pose, rs.base_pose, sizeof m.base_pose);
        memcpy(m.current_mps, rs.current_mps, sizeof m.current_mps);
        m.fluid_density = rs.fluid_density;
        static uwmp_lcm_box_t b[8];
        static int32_t cubes[8][3];
        static int32_t *crow[8];
        m.num_boxes = rs.num_boxes % 9;
        m.num_cubes = rs.num_cubes % 9;
        if (size < m.num_boxes * sizeof b[0] + m.num_cubes * sizeof cubes[0])
            return 0;
        memcpy(b, data, m.num_boxes * sizeof b[0]);
        data += m.num_boxes * sizeof b[0];
        memcpy(cubes, data, m.num_cubes * sizeof cubes[0]);
        for (int i = 0; i < 8; i++)
            crow[i] = cubes[i];
        m.boxes = b;
        m.cubes = crow;
        const uwmp_err_t e = uwmp_bridge_scene_from_msg(&m, &scene_in, &f);
        check_fault(e, &f);
        if (e == UWMP_OK) {
            uwmp_lcm_scene_t m2;
            uwmp_bridge_scene_to_msg(&scene_in, 9, 1, boxes, rows, &m2);
            const int n = uwmp_lcm_scene_t_encode(enc, 0, (int)sizeof enc, &m2);
            int32_t id = -1;
            if (n <= 0 || uwmp_bridge_scene_decode(enc, (size_t)n, &scene_out, &id, &f) != UWMP_OK ||
                id != 9) {
                fprintf(stderr, "a valid scene does not survive encode/decode: %s: %s\n", f.field,
                        f.message);
                abort();
            }
        }
        break;
    }
    }
    return 0;
}
