# turtlebot3_nav: eval2/success_rate, mean ± 1 std over seeds (written by cimarl experiment; run in this directory)
set title 'turtlebot3_nav: eval2/success_rate, mean ± 1 std over seeds' noenhanced
set xlabel 'training episodes'
set ylabel 'eval2/success_rate (periodic evaluation)' noenhanced
set key bottom right noenhanced
set grid
set format x '%.0s%c'
set terminal pngcairo size 960,600 font 'Sans,11'
set output 'turtlebot3_turtlebot3_nav_eval2_success_rate.png'
plot 'turtlebot3_turtlebot3_nav_eval2_success_rate.dat' index 0 using 1:($2-$3):($2+$3) with filledcurves fc rgb '#1f77b4' fs transparent solid 0.2 noborder notitle, \
     '' index 0 using 1:2 with lines lc rgb '#1f77b4' lw 2 title 'CIMADDPG', \
     'turtlebot3_turtlebot3_nav_eval2_success_rate.dat' index 1 using 1:($2-$3):($2+$3) with filledcurves fc rgb '#d62728' fs transparent solid 0.2 noborder notitle, \
     '' index 1 using 1:2 with lines lc rgb '#d62728' lw 2 title 'MADDPG', \
     'turtlebot3_turtlebot3_nav_eval2_success_rate.dat' index 2 using 1:($2-$3):($2+$3) with filledcurves fc rgb '#2ca02c' fs transparent solid 0.2 noborder notitle, \
     '' index 2 using 1:2 with lines lc rgb '#2ca02c' lw 2 title 'DDPG'
set output
set terminal svg size 960,600 dynamic font 'Sans,11'
set output 'turtlebot3_turtlebot3_nav_eval2_success_rate.svg'
replot
set output
