# gnuplot docs/images/performance/scaling.gp (from the repository root):
# frame time against the number of spheres, from the data `make bench`
# keeps with BENCH_PLOT=docs/images/performance/scaling (columns: spheres,
# the default ms (machine code; tapes over 1024 instructions pruned per
# cell, the cells' tapes compiled too), native ms, llvmpipe ms, --no-prune ms (the whole
# tape in machine code); docs/performance.md).
set terminal pngcairo size 720,440 font ",10"
set output "docs/images/performance/scaling.png"
set title "800x600, 1 thread: time per frame against scene size"
set xlabel "spheres in the union"
set ylabel "ms per frame"
set logscale xy
set key top left
set grid
plot "docs/images/performance/scaling.dat" using 1:2 with linespoints title "sdfc default (machine code; pruned above 1024 instructions)", \
     "" using 1:5 with linespoints title "sdfc --no-prune (machine code, whole tape)", \
     "" using 1:3 with linespoints title "sdfc --jit (native field)", \
     "" using 1:4 with linespoints title "llvmpipe (--gl-render)"
