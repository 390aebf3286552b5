# Writes the same test in many export formats, for tests/diagnose_recording.cpp (written for demcal's
# tests with the help of a survey of what testing machines and Excel export; run it in this folder). Truth: 20 Hz, 240 mm/min (0.2 mm/sample), 80 samples,
# force 0.3 N + wiggle (first 15), +2 N/sample to 70.3 N at sample 50, drop to 10 N.
import math, os
N = 80
def F(i):
    if i < 15: return 0.3 + 0.05 * math.sin(1.7 * i)
    if i <= 50: return 0.3 + 2.0 * (i - 15) + (0.05 * math.sin(1.7 * i) if i == 15 else 0)
    return max(10.0, 70.3 - 12.0 * (i - 50)) + 0.02 * math.sin(1.3 * i)
T = [0.05 * i for i in range(N)]
X = [0.2 * i for i in range(N)]
FF = [F(i) for i in range(N)]
def fmt(v, nd=4, dec='.'):
    s = f"{v:.{nd}f}"
    return s.replace('.', dec) if dec != '.' else s
def write(name, text, enc='utf-8', nl='\n'):
    data = text.replace('\n', nl)
    with open(name, 'wb') as f: f.write(data.encode(enc) if isinstance(data, str) else data)
def rows(cols, delim=',', quote=False, n=N):
    out = []
    for i in range(n):
        cells = [c(i) for c in cols]
        if quote: cells = [f'"{c}"' for c in cells]
        out.append(delim.join(cells))
    return '\n'.join(out) + '\n'
t = lambda nd=3, dec='.', k=1.0: (lambda i: fmt(T[i] * k, nd, dec))
x = lambda nd=3, dec='.', k=1.0: (lambda i: fmt(X[i] * k, nd, dec))
f = lambda nd=4, dec='.', k=1.0: (lambda i: fmt(FF[i] * k, nd, dec))
sci = lambda arr, k=1.0, dec='.': (lambda i: (f"{arr[i]*k:.4E}").replace('.', dec))

# 01 Instron Bluehill
pre = '"Sample ID:","S1"\n"Date:","12/03/2025 10:31"\n"Method:","Compression.im_tens"\n"Operator:","AB"\n\n'
write('01_instron_bluehill.csv', pre + '"Time","Extension","Load"\n"(s)","(mm)","(N)"\n' + rows([t(5), x(5), f(5)], ',', True), nl='\r\n')
# 02 Bluehill with results table before the raw data
res = '"Results"\n"Maximum Load","Extension at Maximum Load","Time at Maximum Load"\n"(N)","(mm)","(s)"\n"70.30000","10.00000","2.50000"\n\n"Raw data"\n'
write('02_instron_results_first.csv', pre + res + '"Time","Extension","Load"\n"(s)","(mm)","(N)"\n' + rows([t(5), x(5), f(5)], ',', True))
# 03 Bluehill with the speed as three quoted cells
write('03_instron_speed_cells.csv', pre + '"Crosshead speed:","240","mm/min"\n' + '"Time","Extension","Load"\n"(s)","(mm)","(N)"\n' + rows([t(5), x(5), f(5)], ',', True))
# 04 Zwick Latin-1, decimal comma
zpre = 'Prüfvorschrift\tDruckversuch Stroh\nProbe\t1\nPrüfgeschwindigkeit\t240\tmm/min\n\n'
write('04_zwick_latin1.tsv', zpre + 'Prüfzeit\tStandardkraft\tTraversenweg absolut\ns\tN\tmm\n' + rows([t(3, ','), f(4, ','), x(3, ',')], '\t'), enc='latin-1')
# 05 Zwick kN, Standardweg, speed in mm/s (UTF-8)
write('05_zwick_kN.tsv', 'Prüfgeschwindigkeit\t4\tmm/s\n\nPrüfzeit\tStandardweg\tStandardkraft\ns\tmm\tkN\n' + rows([t(3, ','), x(3, ','), f(7, ',', 1e-3)], '\t'))
# 06 Zwick: two speeds in the preamble (the pre-load one after the test one), no time column
write('06_zwick_two_speeds_notime.tsv', 'Prüfgeschwindigkeit\t240\tmm/min\nVorkraft\t0,1\tN\nGeschwindigkeit Vorkraft\t10\tmm/min\n\nStandardweg\tStandardkraft\nmm\tN\n' + rows([x(3, ','), f(4, ',')], '\t'))
# 07 Excel sep=; decimal comma
write('07_excel_sep.csv', 'sep=;\nZeit [s];Weg [mm];Kraft [N]\n' + rows([t(2, ','), x(2, ','), f(4, ',')], ';'), nl='\r\n')
# 08 units in header, brackets and parentheses
write('08_header_units.csv', 'Time [s],Position (mm),Force (N)\n' + rows([t(), x(), f()]))
# 09 "Kraft in N"
write('09_kraft_in_N.csv', 'Zeit in s;Weg in mm;Kraft in N\n' + rows([t(3, ','), x(3, ','), f(4, ',')], ';'))
# 10 "Load/N"
write('10_slash_units.csv', 'Time/s,Extension/mm,Load/N\n' + rows([t(), x(), f()]))
# 11 kN in brackets, Stroke
write('11_stroke_kN.csv', 'Time [s],Stroke [mm],Force [kN]\n' + rows([t(), x(), f(7, '.', 1e-3)]))
# 12 MTS scientific
write('12_mts_sci.csv', '"Time (s)","Crosshead (mm)","Force (kN)"\n' + rows([sci(T), sci(X), sci(FF, 1e-3)], ',', True))
# 13 MTS scientific with decimal comma (tab)
write('13_mts_sci_comma.tsv', 'Time (s)\tCrosshead (mm)\tForce (kN)\n' + rows([sci(T, 1, ','), sci(X, 1, ','), sci(FF, 1e-3, ',')], '\t'))
# 14 Shimadzu Trapezium
write('14_shimadzu.csv', 'Name,Test1\n\nTime,Force,Stroke\nsec,N,mm\n' + rows([t(), f(), x()]))
# 15 Shimadzu kgf
write('15_shimadzu_kgf.csv', 'Time,Force,Stroke\nsec,kgf,mm\n' + rows([t(), f(5, '.', 1 / 9.80665), x()]))
# 16 BOM, CRLF, trailing delimiter, trailing blank lines
write('16_bom_crlf_trailing.csv', '\ufeffTime (s),Extension (mm),Load (N),\n' + rows([t(), x(), f(), lambda i: '']) + '\n\n\n', nl='\r\n')
# 17 final partial row
write('17_partial_last_row.csv', 'Time (s),Extension (mm),Load (N)\n' + rows([t(), x(), f()]) + '4.000,16.0')
# 18 lbf and inches
write('18_lbf_inch.csv', 'Time (s),Extension (in),Load (lbf)\n' + rows([t(), x(6, '.', 1 / 25.4), f(6, '.', 1 / 4.4482216152605)]))
# 19 strain in % (Bluehill's name) instead of extension
write('19_strain_only.csv', '"Time","Tensile strain (Extension)","Load"\n"(s)","(%)","(N)"\n' + rows([t(), x(4, '.', 100 / 20.0), f()], ',', True))
# 20 "Deformation (%)"
write('20_deformation_percent.csv', 'Time (s);Deformation (%);Force (N)\n' + rows([t(3, ','), x(4, ',', 5.0), f(4, ',')], ';'))
# 21 both extension and strain
write('21_ext_and_strain.csv', '"Time","Extension","Load","Tensile strain (Extension)"\n"(s)","(mm)","(N)","(%)"\n' + rows([t(), x(), f(), x(4, '.', 5.0)], ',', True))
# 22 hh:mm:ss.sss time
hms = lambda i: f"00:00:{T[i]:06.3f}"
write('22_hhmmss.csv', 'Time,Extension (mm),Load (N)\n' + rows([hms, x(), f()]))
# 23 German names Zeit/Weg/Last
write('23_zeit_weg_last.csv', 'Zeit;Weg;Last\ns;mm;N\n' + rows([t(3, ','), x(3, ','), f(4, ',')], ';'))
# 24 Time/Deformation/Kraft
write('24_deformation_kraft.csv', 'Time;Deformation;Kraft\ns;mm;N\n' + rows([t(3, ','), x(3, ','), f(4, ',')], ';'))
# 25 compression negative (both)
write('25_negative_both.csv', '"Time","Extension","Load"\n"(s)","(mm)","(N)"\n' + rows([t(), x(3, '.', -1), f(4, '.', -1)], ',', True))
# 26 force negative only
write('26_negative_force.csv', '"Time","Extension","Load"\n"(s)","(mm)","(N)"\n' + rows([t(), x(), f(4, '.', -1)], ',', True))
# 27 CR-only line endings (Excel "CSV (Macintosh)")
write('27_cr_only.csv', 'Time (s),Extension (mm),Load (N)\n' + rows([t(), x(), f()]), nl='\r')
# 28 Excel "Unicode text": UTF-16LE with BOM, tab
write('28_excel_utf16.txt', '\ufeffTime (s)\tExtension (mm)\tLoad (N)\n' + rows([t(), x(), f()], '\t'), enc='utf-16-le', nl='\r\n')
# 29 comma-delimited, every value quoted, decimal comma, 3 decimals
write('29_quoted_decimal_comma.csv', '"Time","Extension","Load"\n"(s)","(mm)","(N)"\n' + rows([t(3, ','), x(3, ','), f(3, ',')], ',', True))
# 30 "Force, N" style (Russian/Chinese exports)
write('30_comma_unit.csv', 'Time, s;Displacement, mm;Force, N\n' + rows([t(3, ','), x(3, ','), f(4, ',')], ';'))
# 31 Latin-1 micro sign
write('31_latin1_micron.tsv', 'Zeit\tWeg\tKraft\ns\tµm\tN\n' + rows([t(3, ','), x(1, ',', 1000), f(4, ',')], '\t'), enc='latin-1')
# 32 Zwick mm/s speed key with unit in the key
write('32_speed_unit_in_key.csv', 'Speed (mm/min): 240\nTime (s),Extension (mm),Load (N)\n' + rows([t(), x(), f()]))

# --- unquoted variants of the quoted files, to see what lies behind the quoting failure ---
preu = 'Sample ID:,S1\nDate:,12/03/2025 10:31\nMethod:,Compression.im_tens\n\n'
write('01u_instron_unquoted.csv', preu + 'Time,Extension,Load\n(s),(mm),(N)\n' + rows([t(5), x(5), f(5)]), nl='\r\n')
resu = 'Results\nMaximum Load,Extension at Maximum Load,Time at Maximum Load\n(N),(mm),(s)\n70.30000,10.00000,2.50000\n\nRaw data\n'
write('02u_results_first_unquoted.csv', preu + resu + 'Time,Extension,Load\n(s),(mm),(N)\n' + rows([t(5), x(5), f(5)]))
resu2 = 'Maximum Load (N),Time at Break (s)\n70.30000,2.50000\n\n'
write('02v_results_load_time.csv', preu + resu2 + 'Time,Extension,Load\n(s),(mm),(N)\n' + rows([t(5), x(5), f(5)]))
write('03u_speed_cells_unquoted.csv', preu + 'Crosshead speed:,240,mm/min\n' + 'Time,Extension,Load\n(s),(mm),(N)\n' + rows([t(5), x(5), f(5)]))
write('12u_mts_sci_unquoted.csv', 'Time (s),Crosshead (mm),Force (kN)\n' + rows([sci(T), sci(X), sci(FF, 1e-3)]))
write('19u_strain_only_unquoted.csv', 'Time,Tensile strain (Extension),Load\n(s),(%),(N)\n' + rows([t(), x(4, '.', 5.0), f()]))
write('19v_strain_only_speed.csv', 'Test speed: 240 mm/min\nTime,Tensile strain,Load\n(s),(%),(N)\n' + rows([t(), x(4, '.', 5.0), f()]))
write('21u_ext_and_strain_unquoted.csv', 'Time,Extension,Load,Tensile strain (Extension)\n(s),(mm),(N),(%)\n' + rows([t(), x(), f(), x(4, '.', 5.0)]))
write('25u_negative_both_unquoted.csv', 'Time,Extension,Load\n(s),(mm),(N)\n' + rows([t(), x(3, '.', -1), f(4, '.', -1)]))
write('26u_negative_force_unquoted.csv', 'Time,Extension,Load\n(s),(mm),(N)\n' + rows([t(), x(), f(4, '.', -1)]))
write('22b_hhmmss_unit.csv', 'Time,Extension,Load\n(hh:mm:ss.sss),(mm),(N)\n' + rows([hms, x(), f()]))
write('22c_hhmmss_s.csv', 'Time (s),Extension (mm),Load (N)\n' + rows([hms, x(), f()]))
# 33 European CSV with a date column (points) and 3-decimal comma values
write('33_date_column_comma3.csv', 'Datum;Zeit [s];Weg [mm];Kraft [N]\n' + rows([lambda i: '12.03.2025', t(3, ','), x(3, ','), f(3, ',')], ';'))
# 34 same without the date column (control)
write('34_comma3_control.csv', 'Zeit [s];Weg [mm];Kraft [N]\n' + rows([t(3, ','), x(3, ','), f(3, ',')], ';'))
# 35 partial last row ending in a delimiter
write('35_partial_trailing_delim.csv', 'Time (s),Extension (mm),Load (N)\n' + rows([t(), x(), f()]) + '4.000,16.000,')
# 36 Zwick Latin-1 with the test speed given as Prüfgeschwindigkeit and a time column: declared vs data
write('36_zwick_two_speeds_time.tsv', 'Prüfgeschwindigkeit\t240\tmm/min\nGeschwindigkeit Vorkraft\t10\tmm/min\n\nPrüfzeit\tStandardweg\tStandardkraft\ns\tmm\tN\n' + rows([t(3, ','), x(3, ','), f(4, ',')], '\t'), enc='latin-1')
# 37 two test speeds that differ (neither a preload's, both named as the test's): refused, not one of them picked
write('37_two_test_speeds.tsv', 'Prüfgeschwindigkeit\t240\tmm/min\nTraversengeschwindigkeit\t10\tmm/min\n\nStandardweg\tStandardkraft\nmm\tN\n' + rows([x(3, ','), f(4, ',')], '\t'))
# --- added with the reader's second round (a review's adversarial cases) ---
H = 'Time (s),Extension (mm),Load (N)\n'
# 38 two tests in one file: refused, neither picked
write('38_two_curves.csv', H + rows([t(), x(), f()], n=60) + '\n' + H + rows([t(), x(), f(4, '.', 2.0)]))
# 39 a results block after the curve: the curve read, the block named in the notes
write('39_results_after.csv', H + rows([t(), x(), f()]) + '\nResults\nMaximum Load (N),Time at Maximum Load (s)\n70.3,2.5\n')
# 40 a results table above the curve whose first column is the speed
write('40_results_table_speed.csv', 'Speed (mm/min),Maximum Load (N),Time at Break (s)\n240,70.3,2.5\n\n' + H + rows([t(), x(), f()]))
# 41 UTF-16LE without its byte-order mark
write('41_utf16_no_bom.txt', 'Time\tExtension\tLoad\n(s)\t(mm)\t(N)\n' + rows([t(), x(), f()], '\t'), enc='utf-16-le')
# 42 force in mN as whole numbers with points between thousands (70.300 mN = 70.3 N)
mN = lambda sep: (lambda i: f"{round(FF[i] * 1000):,}".replace(',', sep))
write('42_point_thousands_mN.csv', 'Zeit [s];Weg [mm];Kraft [mN]\n' + rows([t(2, ','), x(2, ','), mN('.')], ';'))
# 43 the same with commas between thousands and decimal points elsewhere... none: all whole
write('43_comma_thousands_mN.csv', 'Zeit [ms];Weg [um];Kraft [mN]\n' + rows([lambda i: str(50 * i), lambda i: f"{200 * i:,}", mN(',')], ';'))
# 44 decimal commas and decimal points mixed: refused
write('44_mixed_decimal_marks.csv', 'Zeit [s];Weg [mm];Kraft [N]\n' + rows([t(3, ','), x(3, '.'), f(4, ',')], ';'))
# 45 every row in one pair of quotes
write('45_whole_row_quoted.csv', '"Time (s),Extension (mm),Load (N)"\n' + ''.join(f'"{l}"\n' for l in rows([t(), x(), f()]).splitlines()))
# 46 CR CR LF line ends (a CR LF file saved again) with a results table first
write('46_crcrlf_results_first.csv', 'Maximum Load (N),Time at Break (s)\n70.3,2.5\n\n' + H + rows([t(), x(), f()]), nl='\r\r\n')
# 47 the test speed named as the speed after the preload
write('47_speed_after_preload.tsv', 'Vorkraft\t0,1\tN\nPrüfgeschwindigkeit nach Vorkraft\t240\tmm/min\n\nStandardweg\tStandardkraft\nmm\tN\n' + rows([x(3, ','), f(4, ',')], '\t'))
# 48 a quoted "key: value" cell followed by the value's cells
write('48_quoted_key_cells.csv', '"Speed: crosshead","240","mm/min"\n' + H + rows([t(), x(), f()]))
# 49 UTF-8 with one stray Latin-1 byte in the preamble (µm in the header stays UTF-8)
with open('49_utf8_stray_byte.csv', 'wb') as out:
    out.write('Operator: M\xfcller\n'.encode('latin-1') + ('Time (s),Extension (µm),Load (N)\n' + rows([t(), x(1, '.', 1000), f()])).encode('utf-8'))
# 50 a spreadsheet (.xlsx is a zip archive) given as a recording: refused
with open('50_spreadsheet.xlsx', 'wb') as out:
    out.write(b'PK\x03\x04\x14\x00\x06\x00\x08\x00\x00\x00!\x00' + bytes(range(256)) * 4)
