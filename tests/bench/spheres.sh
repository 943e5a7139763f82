#!/bin/sh
# spheres.sh N: a scene of N spheres in a square grid on no floor, viewed
# from above at an angle (docs/performance.md, "Scaling with the scene"):
# a union written as lets of at most ten parts each, so that no expression
# nests deeper than ten.
n=${1:?usage: spheres.sh N}
awk -v n="$n" 'BEGIN {
    side = int(sqrt(n) + 0.999)
    printf "// %d spheres (tests/bench/spheres.sh)\n", n
    printf "camera { from: [0, %g, %g]; at: [0, 0, 0]; fov: 45; }\n", side * 0.9 + 1, side * 1.2 + 2
    printf "light  { dir: [-1, -2, -1]; color: [1, 1, 1]; }\n"
    m = 0
    for (i = 0; i < n; i += 10) {
        printf "let g0_%d = ", m
        for (k = i; k < i + 10 && k < n; k++)
            printf "%ssphere(0.4).translate([%g, 0.4, %g])", (k > i ? " | " : ""), (k % side) - (side - 1) / 2, int(k / side) - (side - 1) / 2
        print ";"
        m++
    }
    level = 0
    while (m > 1) {
        mm = 0
        for (i = 0; i < m; i += 10) {
            printf "let g%d_%d = ", level + 1, mm
            for (k = i; k < i + 10 && k < m; k++)
                printf "%sg%d_%d", (k > i ? " | " : ""), level, k
            print ";"
            mm++
        }
        m = mm
        level++
    }
    printf "scene g%d_0;\n", level
}'
