# turtlebot3_nav: training episode return (moving mean of 10 logged lines), mean ± 1 std over seeds (written by bench/turtlebot3_figures.sh; run in this directory)
set title 'turtlebot3_nav: training episode return (moving mean of 10 logged lines), mean ± 1 std over seeds' noenhanced
set xlabel 'training episodes'
set ylabel 'episode return (per robot: +10 reached, -10 collided)'
set key top left noenhanced
set grid
set terminal pngcairo size 960,600 font 'Sans,11'
set output 'turtlebot3_return.png'
plot 'turtlebot3_return.dat' index 0 using 1:($2-$3):($2+$3) with filledcurves fc rgb '#1f77b4' fs transparent solid 0.2 noborder notitle, \
'' index 0 using 1:2 with linespoints lc rgb '#1f77b4' lw 2 pt 7 ps 0.6 title 'CIMADDPG', \
'turtlebot3_return.dat' index 1 using 1:($2-$3):($2+$3) with filledcurves fc rgb '#2ca02c' fs transparent solid 0.2 noborder notitle, \
'' index 1 using 1:2 with linespoints lc rgb '#2ca02c' lw 2 pt 7 ps 0.6 title 'MADDPG'
set output
set terminal svg size 960,600 dynamic font 'Sans,11'
set output 'turtlebot3_return.svg'
replot
set output
