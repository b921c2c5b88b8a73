function mpc = case5_rated
% Five-bus case with branch ratings (RATE_A, MVA): parallel branches 1-2 rated 100 + 150
% (summed: 250), a pair 2-3 with one unlimited branch (RATE_A = 0: the pair has no rating),
% a transformer listed from its 138-kV side to the 345-kV bus 4 (pandapower turns it high ->
% low voltage; gridnoise keeps the file's 3 -> 4), an unrated branch 4-5 and a branch 5-1
% listed from the higher bus number, rated 75.5.
mpc.version = '2';
mpc.baseMVA = 100;
%% bus data
%	bus_i	type	Pd	Qd	Gs	Bs	area	Vm	Va	baseKV	zone	Vmax	Vmin
mpc.bus = [
	1	3	0	0	0	0	1	1	0	138	1	1.1	0.9;
	2	2	0	0	0	0	1	1	0	138	1	1.1	0.9;
	3	1	60	10	0	0	1	1	0	138	1	1.1	0.9;
	4	1	50	10	0	0	1	1	0	345	1	1.1	0.9;
	5	1	40	5	0	0	1	1	0	345	1	1.1	0.9;
];
%% generator data
%	bus	Pg	Qg	Qmax	Qmin	Vg	mBase	status	Pmax	Pmin
mpc.gen = [
	1	90	0	300	-300	1	100	1	200	0;
	2	60	0	300	-300	1	100	1	150	0;
];
%% branch data
%	fbus	tbus	r	x	b	rateA	rateB	rateC	ratio	angle	status	angmin	angmax
mpc.branch = [
	1	2	0.01	0.10	0	100	0	0	0	0	1	-360	360;
	2	1	0.01	0.20	0	150	0	0	0	0	1	-360	360;
	2	3	0.01	0.25	0	120	0	0	0	0	1	-360	360;
	2	3	0.01	0.30	0	0	0	0	0	0	1	-360	360;
	3	4	0.00	0.20	0	80	0	0	1.02	0	1	-360	360;
	4	5	0.01	0.10	0	0	0	0	0	0	1	-360	360;
	5	1	0.01	0.30	0	75.5	0	0	1	0	1	-360	360;
];
