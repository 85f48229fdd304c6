/* Size probes of the C ABI, like ../src/bin/footprint_*.rs: compiled with
 * -DPROBE=0 (the shell: board support and an opaque input and output, no
 * library call), 1 (the controller's chain: load the built-in set,
 * predict, the conservative disc limit) or 2 (the chain and a blob load).
 * scripts/firmware.sh reports each probe's .text minus the shell's. */
#include "board.h"
#include "fertibond_predictor.h"
#if PROBE >= 2
#include "blobs.h"
#endif

static volatile float input = 12.0f;
static volatile float output;
#if PROBE >= 1
static FbPredictor active;
static FbScratch scratch;
#endif

int main(void)
{
    float m = input;
#if PROBE == 0
    output = m * 2.0f;
#else
    const FbGeometry g = {0.10f, 1.5f};
    FbPrediction p;
    float lower = 0.0f;
    fb_init(&active);
    FbStatus s = fb_load_builtin(&active, &scratch);
#if PROBE >= 2
    s = fb_load_blob(&active, &scratch, PAPER_BLOB, sizeof(PAPER_BLOB));
#endif
    if (s == FB_OK && fb_predict(&active, m, &g, &p) == FB_OK &&
        fb_conservative_disc_limit_rpm(&active, m, &g, FB_CONFIDENCE_P95, &lower) == FB_OK)
        output = p.disc_speed_limit_rpm + lower;
#endif
    return output > 0.0f ? 0 : 1;
}
