function mpc = case6_genfuel
% case6_balanced with fuel types (mpc.genfuel, one entry per mpc.gen row): a coal slack at
% bus 1, wind at bus 2, solar at bus 3, and an out-of-service wind unit at load bus 5
% (out of service: not a renewable bus). Renewable buses: 2 and 3.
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
	5	0	0	50	-50	1	100	0	50	0;
];
%% generator fuel types
mpc.genfuel = {
	'coal';
	'wind';
	'solar';
	'wind';
};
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
