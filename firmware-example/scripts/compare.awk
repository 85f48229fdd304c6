# Compares the `PRED`, `BOUNDS`, `CTRL` and `BLOB` `key=value ...` lines of two files: the firmware's output
# under QEMU (first file) and the host reference (second file).
#
#   awk -v rtol=1e-5 -f compare.awk firmware.txt host.txt
#
# Line k of the firmware must name the same keys, in the same order, as line
# k of the host. Numeric values must agree to |a - b| <= rtol * max(|a|, |b|)
# (so two exact zeros agree); anything else (an error name) must be equal as
# text. Exits 1 on any mismatch, on differing line counts, or when no line
# was compared at all, so a silent firmware cannot pass.

function isnum(s) {
    return s ~ /^[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$/
}
function abs(x) { return x < 0 ? -x : x }

$1 != "PRED" && $1 != "CTRL" && $1 != "BLOB" && $1 != "BOUNDS" { next }
FILENAME == ARGV[1] { fw[++nfw] = $0; next }
FILENAME == ARGV[2] { host[++nhost] = $0; next }

END {
    bad = 0
    if (rtol == "") rtol = 1e-5
    if (nfw != nhost) {
        printf "compare: MISMATCH: firmware printed %d PRED/BOUNDS/CTRL/BLOB lines, host %d\n", nfw, nhost
        bad = 1
    }
    if (nfw == 0) {
        print "compare: FAIL: no PRED/BOUNDS/CTRL/BLOB lines to compare"
        exit 1
    }
    worst = 0; worst_where = "(none)"; nvalues = 0
    n = nfw < nhost ? nfw : nhost
    for (i = 1; i <= n; i++) {
        nf = split(fw[i], a, " ")
        nh = split(host[i], b, " ")
        if (nf != nh) {
            printf "compare: MISMATCH line %d: %d fields vs %d\n  fw:   %s\n  host: %s\n", i, nf, nh, fw[i], host[i]
            bad = 1
            continue
        }
        for (j = 2; j <= nf; j++) {
            split(a[j], ka, "="); split(b[j], kb, "=")
            if (ka[1] != kb[1]) {
                printf "compare: MISMATCH line %d: key %s vs %s\n", i, ka[1], kb[1]
                bad = 1
                continue
            }
            va = substr(a[j], length(ka[1]) + 2); vb = substr(b[j], length(kb[1]) + 2)
            if (isnum(va) && isnum(vb)) {
                x = va + 0; y = vb + 0
                scale = abs(x) > abs(y) ? abs(x) : abs(y)
                d = abs(x - y)
                rel = scale > 0 ? d / scale : 0
                nvalues++
                if (rel > worst) { worst = rel; worst_where = sprintf("line %d %s", i, ka[1]) }
                if (d > rtol * scale) {
                    printf "compare: MISMATCH line %d %s: firmware %s host %s (relative difference %.3g > %g)\n", i, ka[1], va, vb, rel, rtol
                    bad = 1
                }
            } else if (va != vb) {
                printf "compare: MISMATCH line %d %s: firmware '%s' host '%s'\n", i, ka[1], va, vb
                bad = 1
            }
        }
    }
    printf "compare: %d lines, %d numeric values; largest relative difference %.3g (%s); tolerance %g\n", n, nvalues, worst, worst_where, rtol
    exit bad
}
