design:
  meta:
    upper:
      v: null
      range:
      - FittedShirt
      - Shirt
      - null
      type: select_null
      default_prob: 0.3
    wb:
      v: null
      range:
      - StraightWB
      - FittedWB
      - null
      type: select_null
      default_prob: 0.5
    bottom:
      v: SkirtCircle
      range:
      - SkirtCircle
      - AsymmSkirtCircle
      - GodetSkirt
      - Pants
      - Skirt2
      - SkirtManyPanels
      - PencilSkirt
      - SkirtLevels
      - null
      type: select_null
      default_prob: 0.3
  waistband:
    waist:
      v: 1.0
      range:
      - 1.0
      - 2
      type: float
      default_prob: 0.7
    width:
      v: 0.2
      range:
      - 0.1
      - 1.0
      type: float
      default_prob: 0.5
  shirt:
    strapless:
      v: true
      range:
      - true
      - false
      type: bool
      default_prob: 0.8
    length:
      v: 2.525500362399734
      range:
      - 0.5
      - 3.5
      type: float
      default_prob: 0.7
    width:
      v: 1.05
      range:
      - 1.0
      - 1.3
      type: float
      default_prob: 0.4
    flare:
      v: 1.568939782250314
      range:
      - 0.7
      - 1.6
      type: float
      default_prob: 0.4
  collar:
    f_collar:
      v: Bezier2NeckHalf
      range:
      - CircleNeckHalf
      - CurvyNeckHalf
      - VNeckHalf
      - SquareNeckHalf
      - TrapezoidNeckHalf
      - CircleArcNeckHalf
      - Bezier2NeckHalf
      type: select
      default_prob: 0.4
    b_collar:
      v: Bezier2NeckHalf
      range:
      - CircleNeckHalf
      - CurvyNeckHalf
      - VNeckHalf
      - SquareNeckHalf
      - TrapezoidNeckHalf
      - CircleArcNeckHalf
      - Bezier2NeckHalf
      type: select
      default_prob: 0.8
    width:
      v: 0.9168187058126995
      range:
      - -0.5
      - 1
      type: float
      default_prob: 0.4
    fc_depth:
      v: 0.3290382293769721
      range:
      - 0.3
      - 2
      type: float
      default_prob: 0.3
    bc_depth:
      v: 0.63119370982998
      range:
      - 0
      - 2
      type: float
      default_prob: 0.4
    fc_angle:
      v: 110
      range:
      - 70
      - 110
      type: int
    bc_angle:
      v: 90
      range:
      - 70
      - 110
      type: int
    f_bezier_x:
      v: 0.2513829496439693
      range:
      - 0.05
      - 0.95
      type: float
      default_prob: 0.4
    f_bezier_y:
      v: 0.5596056909400122
      range:
      - 0.05
      - 0.95
      type: float
      default_prob: 0.4
    b_bezier_x:
      v: 0.15
      range:
      - 0.05
      - 0.95
      type: float
      default_prob: 0.4
    b_bezier_y:
      v: 0.5161146718294133
      range:
      - 0.05
      - 0.95
      type: float
      default_prob: 0.4
    f_flip_curve:
      v: false
      range:
      - true
      - false
      type: bool
      default_prob: 0.8
    b_flip_curve:
      v: false
      range:
      - true
      - false
      type: bool
      default_prob: 0.8
    component:
      style:
        v: null
        range:
        - Turtle
        - SimpleLapel
        - Hood2Panels
        - null
        type: select_null
        default_prob: 0.6
      depth:
        v: 7
        range:
        - 2
        - 8
        type: int
      lapel_standing:
        v: false
        range:
        - true
        - false
        type: bool
      hood_depth:
        v: 1.9599808915791446
        range:
        - 1
        - 2
        type: float
        default_prob: 0.6
      hood_length:
        v: 1
        range:
        - 1
        - 1.5
        type: float
        default_prob: 0.6
  sleeve:
    sleeveless:
      v: false
      range:
      - true
      - false
      type: bool
      default_prob: 0.7
    armhole_shape:
      v: ArmholeCurve
      range:
      - ArmholeSquare
      - ArmholeAngle
      - ArmholeCurve
      type: select
      default_prob: 0.7
    length:
      v: 0.9866737558487052
      range:
      - 0.1
      - 1.15
      type: float
    connecting_width:
      v: 0.9022795520754863
      range:
      - 0
      - 2
      type: float
      default_prob: 0.6
    end_width:
      v: 0.38649306289729235
      range:
      - 0.2
      - 2
      type: float
      default_prob: 0.4
    sleeve_angle:
      v: 37
      range:
      - 10
      - 50
      type: int
    opening_dir_mix:
      v: 0.1
      range:
      - -0.9
      - 0.8
      type: float
      default_prob: 1.0
    standing_shoulder:
      v: false
      range:
      - true
      - false
      type: bool
      default_prob: 0.8
    standing_shoulder_len:
      v: 8.691460641079603
      range:
      - 4
      - 10
      type: float
    connect_ruffle:
      v: 1
      range:
      - 1
      - 2
      type: float
      default_prob: 0.4
    smoothing_coeff:
      v: 0.2341530283693091
      range:
      - 0.1
      - 0.4
      type: float
      default_prob: 0.8
    cuff:
      type:
        v: null
        range:
        - CuffBand
        - CuffSkirt
        - CuffBandSkirt
        - null
        type: select_null
      top_ruffle:
        v: 1.4848886984099066
        range:
        - 1
        - 3
        type: float
      cuff_len:
        v: 0.39281515103467296
        range:
        - 0.05
        - 0.9
        type: float
        default_prob: 0.7
      skirt_fraction:
        v: 0.5
        range:
        - 0.1
        - 0.9
        type: float
        default_prob: 0.5
      skirt_flare:
        v: 1.7070721928911654
        range:
        - 1
        - 2
        type: float
      skirt_ruffle:
        v: 1.1789173890801488
        range:
        - 1
        - 1.5
        type: float
        default_prob: 0.3
  left:
    enable_asym:
      v: false
      range:
      - true
      - false
      type: bool
      default_prob: 0.8
    shirt:
      strapless:
        v: false
        range:
        - true
        - false
        type: bool
        default_prob: 0.8
      width:
        v: 1.0
        range:
        - 1.0
        - 1.3
        type: float
        default_prob: 0.4
      flare:
        v: 1.0295867154871994
        range:
        - 0.7
        - 1.6
        type: float
        default_prob: 0.4
    collar:
      f_collar:
        v: CircleArcNeckHalf
        range:
        - CircleNeckHalf
        - CurvyNeckHalf
        - VNeckHalf
        - SquareNeckHalf
        - TrapezoidNeckHalf
        - CircleArcNeckHalf
        - Bezier2NeckHalf
        type: select
        default_prob: 0.4
      b_collar:
        v: CircleNeckHalf
        range:
        - CircleNeckHalf
        - CurvyNeckHalf
        - VNeckHalf
        - SquareNeckHalf
        - TrapezoidNeckHalf
        - CircleArcNeckHalf
        - Bezier2NeckHalf
        type: select
        default_prob: 0.8
      width:
        v: 0.7444298053563737
        range:
        - 0
        - 1
        type: float
        default_prob: 0.4
      fc_angle:
        v: 94
        range:
        - 70
        - 110
        type: int
      bc_angle:
        v: 81
        range:
        - 70
        - 110
        type: int
      f_bezier_x:
        v: 0.5
        range:
        - 0.05
        - 0.95
        type: float
        default_prob: 0.4
      f_bezier_y:
        v: 0.37335872772904743
        range:
        - 0.05
        - 0.95
        type: float
      b_bezier_x:
        v: 0.44179915642945344
        range:
        - 0.05
        - 0.95
        type: float
        default_prob: 0.4
      b_bezier_y:
        v: 0.3706857987681516
        range:
        - 0.05
        - 0.95
        type: float
      f_flip_curve:
        v: false
        range:
        - true
        - false
        type: bool
        default_prob: 0.8
      b_flip_curve:
        v: false
        range:
        - true
        - false
        type: bool
        default_prob: 0.8
    sleeve:
      sleeveless:
        v: true
        range:
        - true
        - false
        type: bool
        default_prob: 0.7
      armhole_shape:
        v: ArmholeSquare
        range:
        - ArmholeSquare
        - ArmholeAngle
        - ArmholeCurve
        type: select
        default_prob: 0.7
      length:
        v: 1.1141775633024067
        range:
        - 0.1
        - 1.15
        type: float
      connecting_width:
        v: 0.2
        range:
        - 0
        - 2
        type: float
        default_prob: 0.6
      end_width:
        v: 1.5144354096335524
        range:
        - 0.2
        - 2
        type: float
        default_prob: 0.4
      sleeve_angle:
        v: 28
        range:
        - 10
        - 50
        type: int
      opening_dir_mix:
        v: 0.2
        range:
        - -0.9
        - 0.8
        type: float
        default_prob: 1.0
      standing_shoulder:
        v: false
        range:
        - true
        - false
        type: bool
        default_prob: 0.8
      standing_shoulder_len:
        v: 9.985343838833558
        range:
        - 4
        - 10
        type: float
      connect_ruffle:
        v: 1.4616014457673707
        range:
        - 1
        - 2
        type: float
        default_prob: 0.4
      smoothing_coeff:
        v: 0.3574427852466163
        range:
        - 0.1
        - 0.4
        type: float
        default_prob: 0.8
      cuff:
        type:
          v: CuffBandSkirt
          range:
          - CuffBand
          - CuffSkirt
          - CuffBandSkirt
          - null
          type: select_null
        top_ruffle:
          v: 1.8301621571774518
          range:
          - 1
          - 2
          type: float
        cuff_len:
          v: 0.4353419211121666
          range:
          - 0.05
          - 0.9
          type: float
          default_prob: 0.7
        skirt_fraction:
          v: 0.7107863135993345
          range:
          - 0.1
          - 0.9
          type: float
          default_prob: 0.5
        skirt_flare:
          v: 1.8727505388100416
          range:
          - 1
          - 2
          type: float
        skirt_ruffle:
          v: 1.4540921383029504
          range:
          - 1
          - 1.5
          type: float
          default_prob: 0.3
  skirt:
    length:
      v: 0.07556130809248651
      range:
      - -0.2
      - 0.95
      type: float
    rise:
      v: 0.8272389217910312
      range:
      - 0.5
      - 1
      type: float
      default_prob: 0.3
    ruffle:
      v: 1.7637107277362976
      range:
      - 1
      - 2
      type: float
      default_prob: 0.3
    bottom_cut:
      v: 0
      range:
      - 0
      - 0.9
      type: float
      default_prob: 0.3
    flare:
      v: 0
      range:
      - 0
      - 20
      type: int
      default_prob: 0.5
  flare-skirt:
    length:
      v: 0.05109942558353897
      range:
      - -0.2
      - 0.95
      type: float
    rise:
      v: 0.6814859926418824
      range:
      - 0.5
      - 1
      type: float
      default_prob: 0.3
    suns:
      v: 0.6104604518315748
      range:
      - 0.1
      - 1.95
      type: float
    skirt-many-panels:
      n_panels:
        v: 5
        range:
        - 4
        - 15
        type: int
      panel_curve:
        v: -0.35
        range:
        - -0.35
        - -0.25
        - -0.15
        - 0
        - 0.15
        - 0.25
        - 0.35
        - 0.45
        type: select
    asymm:
      front_length:
        v: 0.5
        range:
        - 0.1
        - 0.9
        type: float
        default_prob: 0.5
    cut:
      add:
        v: true
        range:
        - true
        - false
        type: bool
        default_prob: 0.6
      depth:
        v: 0.5
        range:
        - 0.05
        - 0.95
        type: float
        default_prob: 0.6
      width:
        v: 0.3282301927987164
        range:
        - 0.05
        - 0.4
        type: float
      place:
        v: -0.18654579400678695
        range:
        - -1
        - 1
        type: float
  godet-skirt:
    base:
      v: PencilSkirt
      range:
      - Skirt2
      - PencilSkirt
      type: select
      default_prob: 0.7
    insert_w:
      v: 36
      range:
      - 10
      - 50
      type: int
    insert_depth:
      v: 28
      range:
      - 10
      - 50
      type: int
    num_inserts:
      v: 10
      range:
      - 4
      - 6
      - 8
      - 10
      - 12
      type: select
    cuts_distance:
      v: 2
      range:
      - 0
      - 10
      type: int
  pencil-skirt:
    length:
      v: 0.8176177122578399
      range:
      - 0.2
      - 0.95
      type: float
    rise:
      v: 0.7740394847160639
      range:
      - 0.5
      - 1
      type: float
      default_prob: 0.3
    flare:
      v: 1.0
      range:
      - 0.6
      - 1.5
      type: float
      default_prob: 0.3
    low_angle:
      v: 0
      range:
      - -30
      - 30
      type: int
      default_prob: 0.7
    front_slit:
      v: 0.8749614488847892
      range:
      - 0
      - 0.9
      type: float
      default_prob: 0.4
    back_slit:
      v: 0.3505189661587218
      range:
      - 0
      - 0.9
      type: float
      default_prob: 0.4
    left_slit:
      v: 0
      range:
      - 0
      - 0.9
      type: float
      default_prob: 0.6
    right_slit:
      v: 0
      range:
      - 0
      - 0.9
      type: float
      default_prob: 0.6
    style_side_cut:
      v: null
      range:
      - Sun
      - SIGGRAPH_logo
      type: select_null
      default_prob: 1.0
  levels-skirt:
    base:
      v: AsymmSkirtCircle
      range:
      - Skirt2
      - PencilSkirt
      - SkirtCircle
      - AsymmSkirtCircle
      type: select
    level:
      v: AsymmSkirtCircle
      range:
      - Skirt2
      - SkirtCircle
      - AsymmSkirtCircle
      type: select
    num_levels:
      v: 2
      range:
      - 1
      - 5
      type: int
    level_ruffle:
      v: 1.4759083772295958
      range:
      - 1
      - 1.7
      type: float
    length:
      v: 0.22247846782213299
      range:
      - 0.2
      - 0.95
      type: float
    rise:
      v: 0.8033373862855482
      range:
      - 0.5
      - 1
      type: float
      default_prob: 0.3
    base_length_frac:
      v: 0.34078805426519987
      range:
      - 0.2
      - 0.8
      type: float
  pants:
    length:
      v: 0.21370812077156612
      range:
      - 0.2
      - 0.9
      type: float
    width:
      v: 1.124159155524275
      range:
      - 1.0
      - 1.5
      type: float
      default_prob: 0.5
    flare:
      v: 0.5668272009918207
      range:
      - 0.5
      - 1.2
      type: float
      default_prob: 0.3
    rise:
      v: 0.9139662812802587
      range:
      - 0.5
      - 1
      type: float
      default_prob: 0.3
    cuff:
      type:
        v: CuffBandSkirt
        range:
        - CuffBand
        - CuffSkirt
        - CuffBandSkirt
        - null
        type: select_null
        default_prob: 0.5
      top_ruffle:
        v: 1.6091095908224458
        range:
        - 1
        - 2
        type: float
      cuff_len:
        v: 0.7336776895908098
        range:
        - 0.05
        - 0.9
        type: float
        default_prob: 0.3
      skirt_fraction:
        v: 0.2738320125595082
        range:
        - 0.1
        - 0.9
        type: float
      skirt_flare:
        v: 1.7482831290232306
        range:
        - 1
        - 2
        type: float
      skirt_ruffle:
        v: 1.3366180573712174
        range:
        - 1
        - 1.5
        type: float
