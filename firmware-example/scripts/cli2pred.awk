# Turns the pretty-printed JSON of `fertibond predict --json` (one
# `"key": value` per line) into a `PRED` line in the firmware's format, or
# with `-v kind=bounds` into its `BOUNDS` line (the JSON's `bounds` object),
# so compare.awk can hold the firmware against the host CLI.
#
#   fertibond predict --moisture M --mode table9 --json |
#     awk -v set=builtin -v mode=table9 -v moisture=M -f cli2pred.awk
{
    line = $0
    if (match(line, /"[A-Za-z0-9_]+": */)) {
        key = substr(line, RSTART + 1, RLENGTH - 1)
        sub(/".*/, "", key)
        value = substr(line, RSTART + RLENGTH)
        sub(/,[ \t]*$/, "", value)
        v[key] = value
    }
}
END {
    if (kind == "bounds") {
        n = split("max_load_lower_N max_load_upper_N disc_speed_limit_lower_rpm disc_speed_limit_upper_rpm surface_load_lower_N surface_load_upper_N", keys, " ")
        out = sprintf("BOUNDS set=%s mode=%s confidence=%s moisture_pct=%s", set, mode, v["confidence"], moisture)
    } else {
        n = split("max_load_N A_N_per_m3 B_N_per_m3 C_Pa D_Pa E_mm displacement_at_peak_mm surface_load_N impact_speed_limit_m_per_s disc_speed_limit_rpm", keys, " ")
        out = sprintf("PRED set=%s mode=%s moisture_pct=%s", set, mode, moisture)
    }
    for (i = 1; i <= n; i++) {
        if (!(keys[i] in v)) {
            printf "cli2pred: FAIL: the CLI's JSON has no %s\n", keys[i] > "/dev/stderr"
            exit 1
        }
        out = out " " keys[i] "=" v[keys[i]]
    }
    print out
}
