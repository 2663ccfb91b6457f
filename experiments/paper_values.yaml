# Numbers reported in the paper (Laskey et al., ICRA 2016), with where each comes from.
# The reproduction layer compares our results with these; nothing here is computed.
query_reduction:            # Sec. VI-A: 1 - labels(SHIV)/labels(DAgger) at matched performance
  fig3_driving: 0.71
  fig4_grasping: 0.64
  fig5_needle: 0.67
fig6_miss_rate_percent:     # Fig. 6 (authors' plot data): truly risky states called safe
  confidence: 59
  mmd: 45
  qbc: 40
  novelty: 21
  shiv: 15
fig6_miss_rate_se_percent:
  confidence: 2
  mmd: 4
  qbc: 4
  novelty: 1
  shiv: 2
table1:                     # Table I: sigma -> (final normalised performance, states labelled)
  1: [1.0, 4122]
  50: [1.0, 3864]
  150: [1.0, 1859]
  200: [0.96, 1524]
  250: [0.94, 1536]
  350: [0.45, 521]
