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
# Quantities are SI when written as bare numbers (kg, N/m, kg/s), or strings with units ("56 lb").
#
# Nodes: table 1-9 (1-3 inboard next to the driver bar, 7-9 outboard; 2, 5, 8 on the centre line),
# shaker armature A, B; fixture at the shaker interface G, H; fixture C, D; driver bar E, F;
# interface nodes K (shaker-fixture) and L (fixture).

title = "Los Alamos T-1000 shaker + Kimball 48in x 48in magnesium slip table (Smith 1994)"
''')
out.append('# k in N/m, c in kg/s (Tables 5.10 and 5.11).\nconnection = [')
for pairs,k,c in conn:
    for p in pairs.split():
        out.append(f'  {{ nodes = ["{p[0]}", "{p[1]}"], k = {k}, c = {c}.0 }},')
out.append(']\n')
out.append('# Lumped masses (Table 5.2).')
for n,mass,d in m:
    out.append(f'[[node]]\nname = "{n}"\nmass = "{mass} kg"\ndescription = "{d}"\n')
out.append('''# The shaker drives the armature nodes with one prescribed acceleration (thesis 5.4.1).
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
test_mass_k = 1.6247e9
test_mass_c = 1673.0

# Table 4.1 (TA130 amplifier).
[shaker]
name = "Unholtz-Dickie T-1000 (TA130 amplifier)"
random_force_rms = "8000 lbf"
sine_force_peak = "11000 lbf"
stroke_pp = "1.75 in"
armature_mass = "95 lb"
''')
open('/work/main/assets/los-alamos-t1000.toml','w').write('\n'.join(out))
