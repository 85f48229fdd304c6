# Rewrites the C example's exact floats (`key=<m>p<e>`, meaning m * 2^e)
# as decimals, so compare.awk can hold them against the Rust firmware's
# lines. Lines and other fields pass unchanged.
{
    out = $1
    for (i = 2; i <= NF; i++) {
        f = $i
        eq = index(f, "=")
        v = eq ? substr(f, eq + 1) : ""
        if (v ~ /^-?[0-9]+p-?[0-9]+$/) {
            split(v, me, "p")
            f = substr(f, 1, eq) sprintf("%.17g", me[1] * 2 ^ me[2])
        }
        out = out " " f
    }
    print out
}
