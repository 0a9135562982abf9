m = [('1',11.7,'table, inboard row (next to the driver bar)'),('2',24.0,'table, inboard centre'),('3',11.7,'table, inboard row'),
('4',22.2,'table, middle row'),('5',44.4,'table centre'),('6',22.2,'table, middle row'),('7',11.1,'table, outboard row'),
('8',22.2,'table, outboard centre (usual control point)'),('9',11.1,'table, outboard row'),('A',7.2,'shaker armature'),('B',7.2,'shaker armature'),
('C',3.4,'fixture'),('D',3.4,'fixture'),('E',1.2,'driver bar'),('F',1.2,'driver bar'),('G',10.6,'fixture at the shaker interface'),
('H',10.6,'fixture at the shaker interface'),('K',14.4,'shaker-fixture interface node'),('L',6.8,'fixture interface node')]
# (pairs, k, c)
conn = [
('41 63 74 96','8.1234e8',2409),('52 85','1.6247e9',1673),('42 62 84 86','6.4261e8',1339),('51 53 75 95','6.4261e8',1927),
('21 32','-1.0550e9',229),('54 65','-3.3948e8',335),('87 98','-1.6974e8',229),('BA','-2.2432e10',325),('GA HB','2.2399e10',10840),
('KA KB','4.3865e10',325),('GK HK','4.6446e10',325),('HG','-2.4992e10',317),('CG DH','2.6513e9',7926),('LG LH','5.5688e9',1110),
('CL DL','7.4832e9',1110),('DC','-2.6638e9',317),('EC FD','9.4610e8',5457),('ED FC','1.4946e8',873),('FE','-6.2115e8',764),
('1E 3F','1.5878e9',2442),('2E 2F','4.3688e9',4284)]
out = []
out.append('''# slipsim test description: the Los Alamos Unholtz-Dickie T-1000 shaker with the Kimball
# 48" x 48" x 2" magnesium slip table (E. T. Smith, Slip Table Dynamic Behavior, MIT 1994).
#
# Masses: Table 5.2. Springs: Table 5.10 (k_KA = k_KB = 4.3865e10 N/m; Table 5.14's 4.3685e10 is a
# typo). Dampers: Table 5.11. x-only model: one degree of freedom per node along the excitation.
#
# Sign convention (thesis): a connection's k adds K_ii += k, K_jj += k, K_ij -= k, K_ji -= k, so the
# "shear springs" between nodes side by side across the excitation are negative numbers.
# Every quantity is a string with its unit ("11.7 kg", "56 lb", "8.1234e8 N/m"); a bare number is
# refused, except for pure numbers (Poisson's ratio, a crest factor) and counts.
#
# Nodes: table 1-9 (1-3 inboard next to the driver bar, 7-9 outboard; 2, 5, 8 on the centre line),
# shaker armature A, B; fixture at the shaker interface G, H; fixture C, D; driver bar E, F;
# interface nodes K (shaker-fixture) and L (fixture).

title = "Los Alamos T-1000 shaker + Kimball 48in x 48in magnesium slip table (Smith 1994)"
''')
out.append('# k in N/m, c in kg/s (Tables 5.10 and 5.11).\nconnection = [')
for pairs,k,c in conn:
    for p in pairs.split():
        out.append(f'  {{ nodes = ["{p[0]}", "{p[1]}"], k = "{k} N/m", c = "{c}.0 kg/s" }},')
out.append(']\n')
out.append('# Lumped masses (Table 5.2).')
for n,mass,d in m:
    out.append(f'[[node]]\nname = "{n}"\nmass = "{mass} kg"\ndescription = "{d}"\n')
out.append('''# The shaker's coil drives the armature nodes A, B, shared equally; on the ideal shaker
# (--shaker ideal) they follow one prescribed acceleration (thesis 5.4.1).
[driven]
nodes = ["A", "B"]

# The 17 accelerometers of Figure 4-9: channel name -> node.''')
for n,_,_ in m:
    if n not in 'KL':
        out.append(f'[[channel]]\nname = "{n}"\nnode = "{n}"\n')
out.append('''# The fixture-driver bar pin joint (5.2.2): scaled by --pin-scale, made nonlinear by --joint.
[pin_joint]
connections = [["E", "C"], ["F", "D"], ["E", "D"], ["F", "C"]]

# Test masses (5.4.6, Fig. 5-8) hang from each of their two nodes by a spring equal to k_85.
# The thesis does not give their damping; slipsim uses c_85.
[defaults]
test_mass_k = "1.6247e9 N/m"
test_mass_c = "1673.0 kg/s"

# The shaker: Table 4.1 (T-1000 with the TA130 amplifier) and its drive path (thesis 4.2.1,
# Figures 4-1 and 4-2): the controller's volts -> amplifier -> armature coil. Table 4.1 gives the
# force, stroke and armature ratings but no volts, amps, R, L or Bl; the electrical values below
# are derived from it with the stated assumptions (slipsim derives them the same way when a file
# leaves them out; `slipsim model` prints what it derived).
[shaker]
name = "Unholtz-Dickie T-1000 (TA130 amplifier)"
drive = "voltage"              # "acceleration": the thesis's prescribed armature acceleration
random_force_rms = "8000 lbf"  # Table 4.1, TA130
sine_force_peak = "11000 lbf"  # Table 4.1, TA130
stroke_pp = "1.75 in"          # Table 4.1
armature_mass = "95 lb"        # Table 4.1 (the model's armature nodes carry it; this sets c_s)
# Bl from the rated current and the random rating: 8000 lbf = 35,586 N over 266.667 A.
force_constant = "133.447 N/A"
# R: assumption, half the rated 120 V drops across the coil's resistance at the rated current
# (0.5 x 120 V / 266.667 A). It sets the back-EMF damping Bl^2/R = 79,150 kg/s, which puts the
# bare 95 lb armature's electrically damped pole at 295 Hz: the thesis's "first mode at 300 Hz,
# heavily damped" (4.2.1) read as that pole (`slipsim model` lists it).
coil_resistance = "0.225 ohm"
# L: assumption, an electrical time constant L/R of 0.1 ms (corner R/2piL = 1.6 kHz).
coil_inductance = "22.5 uH"
# k_s: the softest suspension whose static deflection under the rated 11,000 lbf peak stays within
# half the stroke: 48,930 N / 0.875 in. (A plain suspension mode at 300 Hz under the 43.1 kg
# armature would need 1.5e8 N/m, ~70x that: not a physical reading of the thesis's 300 Hz.)
suspension_stiffness = "2.2016e6 N/m"
# c_s: assumption, damping ratio 0.1 of the bare armature on k_s: 2 x 0.1 x sqrt(k_s x 43.09 kg).
suspension_damping = "1948 kg/s"
velocity_peak = "70 in/s"      # assumption: typical of shakers of this class (not in Table 4.1)
# The shaker body is grounded (no body_mass / isolation_stiffness / isolation_damping given).

# The TA130 (Table 4.1: 32 kVA). 120 V rms is an assumption (amplifiers of this size give of the
# order of 100-150 V rms); current = 32 kVA / 120 V; peaks = sqrt(2) x rms; gain: the full 10 V
# of the controller's output drives the amplifier to its 169.7 V peak.
[shaker.amplifier]
preset = "TA130"
name = "TA130"
mode = "voltage"
gain = "16.97 V/V"
voltage_rms = "120 V"
voltage_peak = "169.7 V"
current_rms = "266.667 A"
current_peak = "377.1 A"
power = "32 kVA"
''')
# Written next to this script (run it from anywhere in the checkout).
import os
open(os.path.join(os.path.dirname(os.path.abspath(__file__)), 'los-alamos-t1000.toml'), 'w').write('\n'.join(out))
