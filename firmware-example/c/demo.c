/* The C example: a spreader firmware written in C, linked against the
 * predictor's C ABI (libfertibond_predictor_ffi.a, fertibond_predictor.h).
 *
 * It loads the built-in set, sweeps the Rust firmware demo's moistures in
 * both inverse modes and prints the same `PRED` and `BOUNDS` lines (floats
 * exact, as m*2^e: see board_put_f32), loads the paper set from blobs of
 * format 2 and 1, shows the error codes and messages, and measures the
 * stack of each call by painting. scripts/firmware.sh compares its numbers
 * with the Rust firmware's (1e-6 relative) and sizes it. */
#include "board.h"
#include "fertibond_predictor.h"

/* Produced by scripts/firmware.sh from data/coefficients/paper.blob and
 * tests/fixtures/paper-format1.blob. */
#include "blobs.h"

static FbPredictor active, candidate;
static FbScratch scratch;

static const float SWEEP_PCT[16] = {7.4f, 8.0f, 9.0f, 10.0f, 10.3f, 11.0f, 12.0f, 13.0f,
                                    13.6f, 14.0f, 15.0f, 16.0f, 17.0f, 18.0f, 18.5f, 18.9f};
static const FbGeometry GEOMETRY = {0.10f, 1.5f};
static int failures;

static void kv(const char *key, float v)
{
    board_puts(" ");
    board_puts(key);
    board_puts("=");
    board_put_f32(v);
}

static void status_line(const char *what, FbStatus s)
{
    board_puts("CSTATUS ");
    board_puts(what);
    board_puts(" code=");
    board_put_u32((uint32_t)s);
    board_puts(" message=\"");
    board_puts(fb_status_message(s));
    board_puts("\"\n");
}

static void expect(int ok, const char *what)
{
    if (!ok) {
        board_puts("CHECK FAILED: ");
        board_puts(what);
        board_puts("\n");
        failures++;
    }
}

static void pred_line(const char *set, const char *mode, float m, const FbPrediction *p)
{
    board_puts("PRED set=");
    board_puts(set);
    board_puts(" mode=");
    board_puts(mode);
    kv("moisture_pct", m);
    kv("max_load_N", p->max_load_n);
    kv("A_N_per_m3", p->a_n_per_m3);
    kv("B_N_per_m3", p->b_n_per_m3);
    kv("C_Pa", p->c_pa);
    kv("D_Pa", p->d_pa);
    kv("E_mm", p->e_mm);
    kv("displacement_at_peak_mm", p->displacement_at_peak_mm);
    kv("surface_load_N", p->surface_load_n);
    kv("impact_speed_limit_m_per_s", p->impact_speed_limit_m_per_s);
    kv("disc_speed_limit_rpm", p->disc_speed_limit_rpm);
    board_puts("\n");
}

static void sweep(const char *set, const char *mode)
{
    for (int i = 0; i < 16; i++) {
        FbPrediction p;
        FbStatus s = fb_predict(&active, SWEEP_PCT[i], &GEOMETRY, &p);
        if (s == FB_OK) {
            pred_line(set, mode, SWEEP_PCT[i], &p);
        } else {
            /* the wet end beyond the design box: the disc limit still holds */
            float rpm = 0.0f;
            expect(s == FB_ERR_INFEASIBLE, "only the wet end fails");
            expect(fb_disc_limit_rpm(&active, SWEEP_PCT[i], &GEOMETRY, &rpm) == FB_OK && rpm > 0.0f,
                   "a disc limit where the parameters are infeasible");
            board_puts("CPRED set=");
            board_puts(set);
            kv("moisture_pct", SWEEP_PCT[i]);
            board_puts(" error=infeasible");
            kv("disc_speed_limit_rpm", rpm);
            board_puts("\n");
        }
    }
}

static void bounds_sweep(const char *set)
{
    for (int i = 0; i < 16; i++) {
        FbPrediction p;
        FbBounds b;
        float lower;
        FbStatus s = fb_predict_bounds(&active, SWEEP_PCT[i], &GEOMETRY, FB_CONFIDENCE_P95, &p, &b);
        if (s != FB_OK) continue; /* infeasible at the wet end, as above */
        expect(fb_conservative_disc_limit_rpm(&active, SWEEP_PCT[i], &GEOMETRY, FB_CONFIDENCE_P95,
                                              &lower) == FB_OK &&
                   lower == b.disc_speed_limit_lower_rpm,
               "the conservative limit is the bounds' lower limit");
        expect(b.disc_speed_limit_lower_rpm < p.disc_speed_limit_rpm, "lower limit below the limit");
        board_puts("BOUNDS set=");
        board_puts(set);
        board_puts(" mode=min-distance");
        kv("confidence", 0.95f);
        kv("moisture_pct", SWEEP_PCT[i]);
        kv("max_load_lower_N", b.max_load_lower_n);
        kv("max_load_upper_N", b.max_load_upper_n);
        kv("disc_speed_limit_lower_rpm", b.disc_speed_limit_lower_rpm);
        kv("disc_speed_limit_upper_rpm", b.disc_speed_limit_upper_rpm);
        kv("surface_load_lower_N", b.surface_load_lower_n);
        kv("surface_load_upper_N", b.surface_load_upper_n);
        board_puts("\n");
    }
}

static void stack_figure(const char *name, uint32_t bytes)
{
    board_puts("FIGURE c_stack_");
    board_puts(name);
    board_puts(" ");
    board_put_u32(bytes);
    board_puts(" bytes\n");
}

int main(void)
{
    FbPrediction p;
    FbBounds b;
    float rpm;
    uint32_t worst = 0, used;

    /* Errors before anything is loaded: zeroed storage reads as uninitialized. */
    status_line("predict-before-init", fb_predict(&active, 12.0f, &GEOMETRY, &p));
    expect(fb_predict(&active, 12.0f, &GEOMETRY, &p) == FB_ERR_UNINITIALIZED, "uninitialized");
    expect(fb_init(&active) == FB_OK && fb_init(&candidate) == FB_OK, "init");
    status_line("predict-before-load", fb_predict(&active, 12.0f, &GEOMETRY, &p));

    board_paint_stack();
    expect(fb_load_builtin(&active, &scratch) == FB_OK, "built-in set loads");
    used = board_stack_used();
    stack_figure("load_builtin", used);
    worst = used > worst ? used : worst;

    board_paint_stack();
    expect(fb_predict(&active, 12.0f, &GEOMETRY, &p) == FB_OK, "predict at 12 %");
    used = board_stack_used();
    stack_figure("predict", used);
    worst = used > worst ? used : worst;

    board_paint_stack();
    expect(fb_predict_bounds(&active, 12.0f, &GEOMETRY, FB_CONFIDENCE_P999, &p, &b) == FB_OK,
           "bounds at 12 %");
    used = board_stack_used();
    stack_figure("predict_bounds", used);
    worst = used > worst ? used : worst;

    board_paint_stack();
    expect(fb_conservative_disc_limit_rpm(&active, 12.0f, &GEOMETRY, FB_CONFIDENCE_P95, &rpm) == FB_OK,
           "conservative limit at 12 %");
    used = board_stack_used();
    stack_figure("conservative_limit", used);
    worst = used > worst ? used : worst;

    expect(fb_predict(&active, 12.0f, &GEOMETRY, 0) == FB_ERR_NULL_POINTER, "NULL out");
    expect(fb_predict(0, 12.0f, &GEOMETRY, &p) == FB_ERR_NULL_POINTER, "NULL predictor");
    sweep("builtin", "min-distance");
    bounds_sweep("builtin");
    expect(fb_set_mode(&active, FB_MODE_TABLE9) == FB_OK, "Table-9 mode");
    sweep("builtin", "table9");
    expect(fb_set_mode(&active, FB_MODE_MINIMUM_DISTANCE) == FB_OK, "back to minimum distance");

    /* Bad inputs: codes and messages. */
    status_line("moisture-25", fb_predict(&active, 25.0f, &GEOMETRY, &p));
    status_line("moisture-nan", fb_predict(&active, __builtin_nanf(""), &GEOMETRY, &p));
    status_line("confidence-99", fb_predict_bounds(&active, 12.0f, &GEOMETRY, 99, &p, &b));
    status_line("mode-7", fb_set_mode(&active, 7));

    /* Blob updates into the candidate, switched in only on success. */
    static uint8_t corrupt[sizeof(PAPER_BLOB)];
    for (uint32_t i = 0; i < sizeof(PAPER_BLOB); i++) corrupt[i] = PAPER_BLOB[i];
    corrupt[sizeof(PAPER_BLOB) / 2] ^= 0x10;
    FbStatus s = fb_load_blob(&candidate, &scratch, corrupt, sizeof(corrupt));
    status_line("blob-bit-flip", s);
    expect(s == FB_ERR_BLOB_CRC, "a bit flip fails the CRC");
    expect(fb_predict(&candidate, 12.0f, &GEOMETRY, &p) == FB_ERR_NOT_LOADED, "failed load leaves it unloaded");
    status_line("blob-truncated", fb_load_blob(&candidate, &scratch, PAPER_BLOB, 7));

    board_paint_stack();
    s = fb_load_blob(&candidate, &scratch, PAPER_BLOB, sizeof(PAPER_BLOB));
    used = board_stack_used();
    stack_figure("load_blob", used);
    worst = used > worst ? used : worst;
    status_line("blob-paper", s);
    expect(s == FB_OK, "the paper blob loads");
    sweep("blob-paper", "min-distance");

    s = fb_load_blob(&candidate, &scratch, PAPER_FORMAT1_BLOB, sizeof(PAPER_FORMAT1_BLOB));
    status_line("blob-paper-format1", s);
    expect(s == FB_OK, "a format-1 blob loads");
    s = fb_predict_bounds(&candidate, 12.0f, &GEOMETRY, FB_CONFIDENCE_P95, &p, &b);
    status_line("bounds-format1", s);
    expect(s == FB_ERR_NO_BOUNDS, "a format-1 set has no bounds");
    expect(fb_blob_format_version() == FB_BLOB_FORMAT_VERSION, "format version");

    stack_figure("max", worst);
    if (failures == 0) board_puts("C EXAMPLE OK\n");
    return failures == 0 ? 0 : 1;
}
