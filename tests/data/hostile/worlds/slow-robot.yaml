robot:
  max_linear_m_s: 1e-300
