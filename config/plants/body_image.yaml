# Variant plant: a worse body image — the true moment arms and lengths are further from the
# nominal geometry the shipped joint-to-muscle table was built from (about twice the nominal
# error), so commanded angles are missed by more, everything else as plant.yaml.
base: ../plant.yaml
set:
  body_image_error.r_scale: [0.08, -0.10, 0.06]
  body_image_error.l_offset: [0.0016, -0.0024, 0.0020]
