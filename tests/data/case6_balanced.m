function mpc = case6_balanced
% Six-bus case with a balanced dispatch: generation 100 + 70 + 110 = 280 MW equals the load
% 20 + 100 + 90 + 70 = 280 MW. The slack (bus 1) dispatches 100 MW, which pandapower's
% converter drops (its external grid has no set-point): gridnoise reads it from mpc.gen.
% DC injections (pu on 100 MVA): [1.0, 0.7, 0.9, -1.0, -0.9, -0.7].
mpc.version = '2';
mpc.baseMVA = 100;
%% bus data
%	bus_i	type	Pd	Qd	Gs	Bs	area	Vm	Va	baseKV	zone	Vmax	Vmin
mpc.bus = [
	1	3	0	0	0	0	1	1	0	230	1	1.1	0.9;
	2	2	0	0	0	0	1	1	0	230	1	1.1	0.9;
	3	2	20	5	0	0	1	1	0	230	1	1.1	0.9;
	4	1	100	20	0	0	1	1	0	230	1	1.1	0.9;
	5	1	90	20	0	0	1	1	0	230	1	1.1	0.9;
	6	1	70	10	0	0	1	1	0	230	1	1.1	0.9;
];
%% generator data
%	bus	Pg	Qg	Qmax	Qmin	Vg	mBase	status	Pmax	Pmin
mpc.gen = [
	1	100	0	300	-300	1	100	1	200	0;
	2	70	0	300	-300	1	100	1	150	0;
	3	110	0	300	-300	1	100	1	150	0;
];
%% branch data
%	fbus	tbus	r	x	b	rateA	rateB	rateC	ratio	angle	status	angmin	angmax
mpc.branch = [
	1	2	0.01	0.10	0	0	0	0	0	0	1	-360	360;
	1	4	0.01	0.20	0	0	0	0	0	0	1	-360	360;
	2	3	0.01	0.25	0	0	0	0	0	0	1	-360	360;
	2	5	0.01	0.20	0	0	0	0	0	0	1	-360	360;
	3	6	0.01	0.10	0	0	0	0	0	0	1	-360	360;
	4	5	0.01	0.30	0	0	0	0	0	0	1	-360	360;
	5	6	0.01	0.30	0	0	0	0	0	0	1	-360	360;
];
