function mpc = case5_traps
% Five-bus test case exercising the DC-model traps gridnoise handles:
% parallel branches (1-2 twice), an off-nominal tap (2-3, tap 1.05), a tap of 0 meaning 1
% (3-4), a phase shifter (4-5, 3 degrees), a shunt conductance (bus 4), an unbalanced
% dispatch, and non-consecutive bus numbers.
mpc.version = '2';
mpc.baseMVA = 100;
%% bus data
%	bus_i	type	Pd	Qd	Gs	Bs	area	Vm	Va	baseKV	zone	Vmax	Vmin
mpc.bus = [
	10	3	0	0	0	0	1	1	0	230	1	1.1	0.9;
	20	1	60	10	0	0	1	1	0	230	1	1.1	0.9;
	30	2	40	10	0	0	1	1	0	230	1	1.1	0.9;
	40	1	50	10	5	0	1	1	0	230	1	1.1	0.9;
	50	1	30	5	0	0	1	1	0	230	1	1.1	0.9;
];
%% generator data
%	bus	Pg	Qg	Qmax	Qmin	Vg	mBase	status	Pmax	Pmin
mpc.gen = [
	10	100	0	300	-300	1	100	1	250	0;
	30	60	0	300	-300	1	100	1	150	0;
];
%% branch data
%	fbus	tbus	r	x	b	rateA	rateB	rateC	ratio	angle	status	angmin	angmax
mpc.branch = [
	10	20	0.01	0.10	0	0	0	0	0	0	1	-360	360;
	10	20	0.01	0.20	0	0	0	0	0	0	1	-360	360;
	20	30	0.01	0.25	0	0	0	0	1.05	0	1	-360	360;
	30	40	0.01	0.20	0	0	0	0	0	0	1	-360	360;
	40	50	0.01	0.10	0	0	0	0	1	3	1	-360	360;
	50	10	0.01	0.30	0	0	0	0	0	0	1	-360	360;
	20	50	0.01	0.40	0	0	0	0	0	0	0	-360	360;
];
