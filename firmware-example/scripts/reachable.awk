# Sums the code size of a function and of everything it calls, directly or
# not, from `arm-none-eabi-objdump -d` (mangled names) and
# `arm-none-eabi-nm -S` output:
#
#   awk -v root=REGEX -f reachable.awk <(nm -S ELF) <(objdump -d ELF)
#
# Edges are the branch targets named in `<symbol>` or `<symbol+0x..>`
# operands (bl, b.w, tail calls); indirect calls are not followed (the
# predictor has none). Prints "<bytes> <functions>".
function hex(s,    i, v) {
    v = 0
    s = tolower(s)
    for (i = 1; i <= length(s); i++) v = v * 16 + index("0123456789abcdef", substr(s, i, 1)) - 1
    return v
}
FILENAME == ARGV[1] {
    # nm -S: address size type name
    if (NF >= 4 && $3 ~ /^[tTwW]$/) size[$4] = hex($2)
    next
}
/^[0-9a-f]+ <[^>]+>:$/ {
    fn = $2
    gsub(/^<|>:$/, "", fn)
    next
}
fn != "" && /<[^>]+>/ {
    t = $0
    sub(/.*</, "", t)
    sub(/>.*/, "", t)
    sub(/\+0x[0-9a-f]+$/, "", t)
    if (t != fn) edge[fn] = edge[fn] " " t
}
END {
    for (f in size) if (f ~ root) { stack[++sp] = f; seen[f] = 1 }
    if (sp == 0) { print "reachable: no function matches " root > "/dev/stderr"; exit 1 }
    total = 0; n = 0
    while (sp > 0) {
        f = stack[sp--]
        total += size[f]; n++
        k = split(edge[f], to, " ")
        for (i = 1; i <= k; i++) if (!(to[i] in seen) && (to[i] in size)) { seen[to[i]] = 1; stack[++sp] = to[i] }
    }
    print total, n
}
