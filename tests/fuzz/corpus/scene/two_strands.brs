bezierrt-scene 1
name tiny
camera 0 0 5  0 0 0  0 1 0  40
strand 1
0 0 0 0.1
1 0 0 0.1
2 0 0 0.1
3 0 0 0.1
strand 2
0 1 0 0.1
1 1 0 0.1
2 1 0 0.1
3 1 0 0.1
4 1 0 0.1
5 1 0 0.1
6 1 0 0.1
