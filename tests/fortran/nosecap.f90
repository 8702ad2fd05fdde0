! NOSECAP, reconstructed from the NASA MSFC technical memorandum (Table 2, the Fortran IV listing
! of program NOSECAP, and Table 1, the data file DCAP), as the independent reference for the
! crate's `legacy` integrator.
!
! The algorithm is the listing's: initial conditions of lines 57-90; the derivative block with the
! aerodynamic table look-ups (subroutine TBL, linear in alpha) and the linear interpolation in the
! separation ratio XCHK between bracketing dX/D curves (lines 159-260); subroutine RUNGE, a classical
! fourth-order Runge-Kutta method (IND = 1..4), applied to TH1, TH1D, W1 and U1 with dX/D and the
! pressure force FP held from the start of the step; then X1, Z1 advanced by a second pass of RUNGE
! with constant derivatives (the end-of-step U, W: Euler); FP looked up at the new position;
! subroutine DIST after TIME > 0.0195313 s, with its linear interpolation of DISTIN; the loop ending
! at the first step at or after TSTOP.
!
! The arithmetic is the listing's, operation for operation (every result is bit for bit the one a
! literal transcription gives), written as a Fortran programmer writes a timed loop: RUNGE's four
! stages unrolled in TRAJECTORY; TBL's bracket in alpha found once per derivative evaluation and
! used for every coefficient table; the pair of dX/D curves that XCHK falls between chosen once per
! step (XCHK is held over the step), so only the two curves needed are interpolated; expressions of
! the deck alone (the mass, the envelope line's position in DIST, sin and cos of the initial pitch)
! evaluated once per trajectory, and the end-of-step pitch's sine and cosine shared by the
! velocity, DIST and the next step's first stage. Nothing is printed or allocated inside a
! trajectory: steps are recorded and printed after it.
!
! Where the OCR of the listing is damaged this follows the printed equations of section II and the
! project's reading of the listing (the reference page "NOSECAP: the model, the data, and how the
! OCR was read"):
!   AA = 0.5*RHO*(U1**2 + W1**2)*AREA (the listing's W1*U1 is an OCR slip);
!   U1D = (-XM*W1*TH1D - XM*G*SIN(TH1) + FA + FP)/XM (the listing's U1*TH1D is an OCR slip);
!   W1I = -U1*SIN(TH1) + W1*COS(TH1), W1B = W1I (the listing's U1I);
!   XCHK = X11/REFD, the axial separation along the mated axis over the diameter (the lines that
!   compute it were lost), XCHK = 1 in the sled mode (the listing's line 146);
!   tables as read on that page (assumed breakpoints 0.5 and 0.2, .61 read as .01, etc.).
! Departures from the 1970s program, each deliberate:
!   - REAL(8) throughout (the Sigma V ran single precision), so that rounding is far below the
!     differences being looked for;
!   - TBL clamps at the table ends (the original leaves its output unset outside the table); the
!     clamped look-ups are counted and printed;
!   - degrees per radian is 180/pi; the listing's C = 57.29578 and XTAN2's 57.3 are used only with
!     the option `literal` (to measure what the short constants change);
!   - the deck is read list-directed (commas or blanks), comment lines starting with # or ! are
!     skipped, and the aerodynamic mode comes from the command line instead of an edit of line 146.
!
! Usage: nosecap DECK [proximity|sled] [literal] [time N]
!   Prints one line per step, `STEP k TIME X1 Z1 TH1 TH1D U1 W1` (ft, ft, rad, rad/s, ft/s, ft/s,
!   the seed's frames, step 0 = the initial state), a `DISTIN TIME inches located` line when DIST
!   reports a crossing, and a final `CLAMPS alpha ratio pressure` line.
!   With `time N` it runs the trajectory N times without printing and prints
!   `US_PER_TRAJECTORY value` (wall-clock microseconds per trajectory) and a checksum.
module nosecap_common
  use, intrinsic :: iso_fortran_env, only: dp => real64, i8 => int64
  implicit none
  integer, parameter :: N = 13, L = 12

  ! Aerodynamic data (listing lines 4-56, Reference 3 of the memorandum).
  real(dp), parameter :: AL(N) = [0._dp, 15._dp, 30._dp, 45._dp, 60._dp, 75._dp, 90._dp, &
       105._dp, 120._dp, 135._dp, 150._dp, 165._dp, 180._dp]
  ! CA, dX/D = 1, 0.5, 0.2, 0
  real(dp), parameter :: CAT1(N) = [.4_dp, .42_dp, .38_dp, .25_dp, .1_dp, .02_dp, .22_dp, &
       -.18_dp, -.8_dp, -1.3_dp, -1.38_dp, -1.38_dp, -1.4_dp]
  real(dp), parameter :: CAT2(N) = [.4_dp, .42_dp, .3_dp, .18_dp, 0._dp, -.06_dp, .16_dp, &
       -.19_dp, -.9_dp, -1.3_dp, -1.38_dp, -1.38_dp, -1.4_dp]
  real(dp), parameter :: CAT3(N) = [.4_dp, .42_dp, .28_dp, .1_dp, -.02_dp, -.16_dp, .04_dp, &
       -.2_dp, -1._dp, -1.3_dp, -1.38_dp, -1.38_dp, -1.4_dp]
  real(dp), parameter :: CAT4(N) = [.4_dp, .42_dp, .21_dp, .06_dp, -.1_dp, -.18_dp, 0._dp, &
       -.21_dp, -1._dp, -1.3_dp, -1.38_dp, -1.38_dp, -1.4_dp]
  ! CM, dX/D = 1, 0.5, 0.2, 0
  real(dp), parameter :: XCMT1(N) = [0._dp, .02_dp, .03_dp, .02_dp, -.02_dp, -.05_dp, -.1_dp, &
       -.1_dp, 0._dp, .04_dp, .05_dp, .04_dp, 0._dp]
  real(dp), parameter :: XCMT2(N) = [0._dp, .02_dp, .03_dp, 0._dp, -.03_dp, -.07_dp, -.13_dp, &
       -.12_dp, -.02_dp, .04_dp, .05_dp, .04_dp, 0._dp]
  real(dp), parameter :: XCMT3(N) = [0._dp, .01_dp, .02_dp, -.02_dp, -.04_dp, -.09_dp, -.15_dp, &
       -.13_dp, -.03_dp, .03_dp, .04_dp, .04_dp, 0._dp]
  real(dp), parameter :: XCMT4(N) = [0._dp, .01_dp, .01_dp, -.04_dp, -.08_dp, -.12_dp, -.18_dp, &
       -.14_dp, -.06_dp, .01_dp, .03_dp, .04_dp, 0._dp]
  ! CN, dX/D = 1, 0.5, 0.2, 0.1, 0.05, 0
  real(dp), parameter :: CNT1(N) = [0._dp, .38_dp, .8_dp, .82_dp, .8_dp, .7_dp, .55_dp, .44_dp, &
       .33_dp, .12_dp, -.02_dp, -.1_dp, 0._dp]
  real(dp), parameter :: CNT2(N) = [0._dp, .39_dp, .82_dp, .9_dp, .86_dp, .76_dp, .57_dp, .45_dp, &
       .34_dp, .13_dp, -.02_dp, -.08_dp, 0._dp]
  real(dp), parameter :: CNT3(N) = [0._dp, .4_dp, .84_dp, .98_dp, .96_dp, .81_dp, .61_dp, .46_dp, &
       .35_dp, .14_dp, -.02_dp, -.1_dp, 0._dp]
  real(dp), parameter :: CNT4(N) = [0._dp, .41_dp, .9_dp, 1.01_dp, 1.02_dp, .9_dp, .65_dp, .49_dp, &
       .36_dp, .15_dp, -.02_dp, -.1_dp, 0._dp]
  real(dp), parameter :: CNT5(N) = [0._dp, .42_dp, .97_dp, 1.13_dp, 1.16_dp, 1.05_dp, .72_dp, &
       .51_dp, .37_dp, .16_dp, -.02_dp, -.1_dp, 0._dp]
  real(dp), parameter :: CNT6(N) = [0._dp, .43_dp, 1.12_dp, 1.35_dp, 1.46_dp, 1.4_dp, .85_dp, &
       .53_dp, .39_dp, .17_dp, -.02_dp, -.1_dp, 0._dp]

  ! The curves by dX/D: CN at 1, 0.5, 0.2, 0.1, 0.05, 0; CA and CM at 0, 0.2, 0.5, 1.
  real(dp), parameter :: CNLEV(6) = [1._dp, .5_dp, .2_dp, .1_dp, .05_dp, 0._dp]
  real(dp), parameter :: CNT(N, 6) = reshape([CNT1, CNT2, CNT3, CNT4, CNT5, CNT6], [N, 6])
  real(dp), parameter :: AXLEV(4) = [0._dp, .2_dp, .5_dp, 1._dp]
  real(dp), parameter :: CAT(N, 4) = reshape([CAT4, CAT3, CAT2, CAT1], [N, 4])
  real(dp), parameter :: XCMT(N, 4) = reshape([XCMT4, XCMT3, XCMT2, XCMT1], [N, 4])

  ! Integration step (line 130) and stop time (line 87); at most 64 steps are recorded.
  real(dp), parameter :: DELTA = 0.00390625_dp, TSTOP = 0.16_dp
  integer, parameter :: MAXSTEP = 64

  ! The data file DCAP.
  real(dp) :: A01(L), DPR(L)
  real(dp) :: G, RHO, XLENG, CPP, REFD, XI, ALPH0, DYNPR, GAMMA0, THID0, DV
  real(dp) :: WT, CGP, XCG, ZCG, AREA, XCONE, ZCONE

  ! Options.
  logical :: sled = .false.
  real(dp) :: C = 57.29577951308232_dp      ! degrees per radian
  real(dp) :: CXT = 57.29577951308232_dp    ! XTAN2's degrees per radian

  ! Constants of one trajectory (set by TRAJECTORY before its loop): the listing's expressions
  ! of the deck values, evaluated once with the same operations in the same order.
  real(dp) :: XM, RXM, XMG, HRHO, REFD12, C1P, TH11, STH11, CTH11, XX3, ZZ3, S1P, C1P0, U1B, W1B

  ! Held over one step (listing: XCHK and FP from the start of the step): the pressure force and
  ! the pair of dX/D curves that XCHK falls between, with XCHK's interpolation factor
  ! (XCHK - XCHK1)/(XCHK1 - XCHK2), or one curve alone (lines 159-260).
  real(dp) :: X1, Z1, X11, FP, XCHK
  integer :: cn1, cn2, ax1, ax2
  logical :: cnmix, axmix
  real(dp) :: cnr, axr

  ! What one trajectory leaves: the final time, DIST's report, the recorded steps, the clamps.
  real(dp) :: TIME
  integer :: K, dist_step, dist_located, nstep
  real(dp) :: dist_time, dist_in
  real(dp) :: rec(7, 0:MAXSTEP)
  integer(i8) :: nclamp_alpha, nclamp_ratio, nclamp_pressure

  character(len=*), parameter :: FMT_STEP = '(A,1X,I6,7(1X,ES24.16E3))'

contains

  ! Subroutine TBL: linear interpolation in an ascending table, clamped at both ends here. The
  ! bracket is found once and used for every table at the same abscissa: I is the first point
  ! at or above XIN (the listing's search), ex the table value to take as it is (an exact hit
  ! or a clamp; 0 to interpolate), fr = DX/DX1 for YT(I-1) + DY*(DX/DX1).
  pure subroutine BRACKET(X, NN, XIN, I, ex, fr, clamped)
    integer, intent(in) :: NN
    real(dp), intent(in) :: X(NN), XIN
    integer, intent(out) :: I, ex
    real(dp), intent(out) :: fr
    logical, intent(out) :: clamped
    clamped = .false.
    fr = 0._dp
    if (XIN < X(1)) then
      I = 1
      ex = 1
      clamped = .true.
      return
    end if
    do I = 1, NN
      if (X(I) - XIN < 0._dp) cycle
      if (X(I) - XIN == 0._dp) then
        ex = I
      else
        ex = 0
        fr = (XIN - X(I-1))/(X(I) - X(I-1))
      end if
      return
    end do
    I = NN
    ex = NN
    clamped = .true.
  end subroutine BRACKET

  ! The alpha bracket in the 15-degree table AL: the same result as BRACKET's search, started
  ! at the breakpoint the spacing points to.
  pure subroutine BRACKET_ALPHA(XIN, I, ex, fr, clamped)
    real(dp), intent(in) :: XIN
    integer, intent(out) :: I, ex
    real(dp), intent(out) :: fr
    logical, intent(out) :: clamped
    clamped = .false.
    fr = 0._dp
    if (XIN < AL(1)) then
      I = 1
      ex = 1
      clamped = .true.
      return
    end if
    if (.not. (XIN <= AL(N))) then
      I = N
      ex = N
      clamped = .true.
      return
    end if
    I = min(int(XIN/15._dp) + 1, N)
    do while (AL(I) - XIN < 0._dp)
      I = I + 1
    end do
    do while (I > 1)
      if (AL(I-1) - XIN < 0._dp) exit
      I = I - 1
    end do
    if (AL(I) - XIN == 0._dp) then
      ex = I
    else
      ex = 0
      fr = (XIN - AL(I-1))/(AL(I) - AL(I-1))
    end if
  end subroutine BRACKET_ALPHA

  ! One table at a bracket: YT(I-1) + DY*(DX/DX1) (subroutine TBL's arithmetic).
  pure real(dp) function AT(YT, I, ex, fr)
    real(dp), intent(in) :: YT(:), fr
    integer, intent(in) :: I, ex
    if (ex /= 0) then
      AT = YT(ex)
    else
      AT = YT(I-1) + (YT(I) - YT(I-1))*fr
    end if
  end function AT

  ! Function XTAN2 of the listing: ATAN2 in degrees.
  real(dp) function XTAN2(A, B)
    real(dp), intent(in) :: A, B
    if (B /= 0._dp) then
      XTAN2 = atan2(A, B)*CXT
    else if (A < 0._dp) then
      XTAN2 = -90._dp
    else if (A == 0._dp) then
      XTAN2 = 0._dp
    else
      XTAN2 = 90._dp
    end if
  end function XTAN2

  ! The derivative block (listing lines 125-290) at TH1 = th (sine s, cosine c), W1 = w,
  ! U1 = u, TH1D = thd, with XCHK and FP held: TH1DD, W1D, U1D.
  subroutine DERIVS(s, c, w, u, thd, thdd, wd, ud)
    real(dp), intent(in) :: s, c, w, u, thd
    real(dp), intent(out) :: thdd, wd, ud
    real(dp) :: ALPHA, fr, CN, CA, XCM, AA, FA, FN, XM1
    integer :: I, ex
    logical :: clamped
    ALPHA = XTAN2(w, u)
    call BRACKET_ALPHA(ALPHA, I, ex, fr, clamped)
    if (clamped) nclamp_alpha = nclamp_alpha + 1
    ! Normal force: a ratio at or above a level interpolates between that curve and the one
    ! above (lines 159-192): ((XCHK - XCHK1)/(XCHK1 - XCHK2))*(CNC1 - CNC2) + CNC1.
    CN = AT(CNT(:, cn1), I, ex, fr)
    if (cnmix) CN = cnr*(CN - AT(CNT(:, cn2), I, ex, fr)) + CN
    ! Axial force and pitching moment: a ratio below a level interpolates between that curve
    ! and the one below (lines 193-260).
    XCM = AT(XCMT(:, ax1), I, ex, fr)
    CA = AT(CAT(:, ax1), I, ex, fr)
    if (axmix) then
      XCM = axr*(XCM - AT(XCMT(:, ax2), I, ex, fr)) + XCM
      CA = axr*(CA - AT(CAT(:, ax2), I, ex, fr)) + CA
    end if
    AA = HRHO*(u*u + w*w)*AREA
    XM1 = AA*XCM*REFD12
    FA = -AA*CA
    FN = -AA*CN
    thdd = ((C1P*FN) + XM1)/XI
    wd = RXM*(XM*u*thd + XMG*c + FN)
    ud = RXM*(-XM*w*thd - XMG*s + FA + FP)
  end subroutine DERIVS

  ! X11 (inches along the mated axis), FP, XCHK and its pair of curves at the current X1, Z1.
  subroutine PRESSURE()
    real(dp) :: DPRE, fr
    integer :: I, ex, j
    logical :: clamped
    X11 = (X1*CTH11 - Z1*STH11)*12._dp
    call BRACKET(A01, L, X11, I, ex, fr, clamped)
    if (clamped) nclamp_pressure = nclamp_pressure + 1
    DPRE = AT(DPR, I, ex, fr)
    FP = -DPRE*AREA*144._dp
    if (sled) then
      XCHK = 1._dp
    else
      XCHK = X11/REFD
    end if
    ! CN: the first level at or below XCHK, mixed with the level above it.
    cnmix = .false.
    cn1 = 6
    if (XCHK >= CNLEV(1)) then
      cn1 = 1
    else
      do j = 2, 6
        if (XCHK >= CNLEV(j)) then
          cnmix = .true.
          cn1 = j - 1
          cn2 = j
          cnr = (XCHK - CNLEV(j-1))/(CNLEV(j-1) - CNLEV(j))
          exit
        end if
      end do
    end if
    ! CA, CM: the first level above XCHK, mixed with the level below it.
    axmix = .false.
    ax1 = 4
    if (XCHK < AXLEV(1)) then
      ax1 = 1
    else
      do j = 2, 4
        if (XCHK < AXLEV(j)) then
          axmix = .true.
          ax1 = j - 1
          ax2 = j
          axr = (XCHK - AXLEV(j-1))/(AXLEV(j-1) - AXLEV(j))
          exit
        end if
      end do
    end if
  end subroutine PRESSURE

  ! Subroutine DIST: the thruster-post corner against the drogue-pack envelope line, at the
  ! step's end pitch (sine S, cosine CC); the line's position (XX3, ZZ3, S1P, C1P0) is fixed by
  ! TH11 and set once per trajectory.
  subroutine DIST(S, CC, istep)
    real(dp), intent(in) :: S, CC
    integer, intent(in) :: istep
    real(dp), parameter :: XX1 = -2.552083_dp, ZZ1 = 2.505367_dp
    real(dp), save :: XX8, ZZ8
    real(dp) :: XX5, ZZ5, XX6, ZZ6, XX7, ZZ7
    XX5 = X1 + XX1*CC + ZZ1*S
    ZZ5 = Z1 + ZZ1*CC - XX1*S
    XX6 = XX5 - XX3
    ZZ6 = ZZ5 - ZZ3
    XX7 = XX6*C1P0 + ZZ6*S1P
    ZZ7 = ZZ6*C1P0 - XX6*S1P
    if (.not. (ZZ7 < 0._dp)) then
      XX8 = XX7
      ZZ8 = ZZ7
      dist_located = 1
      return
    end if
    if (dist_located == 1) then
      dist_in = (XX7 - ((ZZ7*(XX8 - XX7))/(ZZ8 - ZZ7)))*12._dp
    else
      ! Across the line at the first check: nothing to interpolate from (the original would use
      ! unset XX8, ZZ8); report where the corner is.
      dist_in = XX7*12._dp
    end if
    dist_time = TIME
    dist_step = istep
    K = 1
  end subroutine DIST

  ! One trajectory: the main program from line 57 to the TSTOP test. With record, each step's
  ! state goes to rec (TIME X1 Z1 TH1 TH1D U1 W1) for printing afterwards; nothing is printed
  ! or allocated here.
  subroutine TRAJECTORY(record)
    logical, intent(in) :: record
    real(dp), parameter :: XX2 = -2.125_dp, ZZ2 = 2.516667_dp, PP = .3131086_dp
    real(dp) :: ALPH, GAMMA, UUU, U1I, W1I, PPO, S0, C0
    ! The state (TH1, W1, U1, TH1D), the start of the step, the stages' increments.
    real(dp) :: TH1, W1, U1, TH1D, SX1, SX2, SX3, SXD, sn, cs
    real(dp) :: C11, C12, C13, CD1, C21, C22, C23, CD2, C31, C32, C33, CD3, C41, C42, C43, CD4
    real(dp) :: thdd, wd, ud, cz, cx
    integer :: istep
    nclamp_alpha = 0
    nclamp_ratio = 0
    nclamp_pressure = 0
    ALPH = ALPH0/C
    GAMMA = GAMMA0/C
    TH1 = ALPH + GAMMA
    UUU = sqrt(2.0_dp*DYNPR/RHO)
    U1I = UUU*cos(GAMMA)
    W1I = -UUU*sin(GAMMA)
    U1B = U1I
    W1B = W1I
    TH1D = THID0/C
    TH11 = TH1
    STH11 = sin(TH11)
    CTH11 = cos(TH11)
    U1 = U1I*cos(TH1) - W1I*sin(TH1) + DV
    W1 = U1I*sin(TH1) + W1I*cos(TH1)
    X1 = XCG
    Z1 = ZCG
    XM = WT/G
    RXM = 1.0_dp/XM
    XMG = XM*G
    HRHO = 0.5_dp*RHO
    REFD12 = REFD/12.0_dp
    C1P = -(XLENG/12.0_dp)*(CGP - CPP)
    ! DIST's envelope line: the drogue-pack corner in the booster frame and its slope.
    S0 = STH11
    C0 = CTH11
    XX3 = XX2*C0 + ZZ2*S0
    ZZ3 = ZZ2*C0 - XX2*S0
    PPO = -TH11 - PP
    S1P = sin(PPO)
    C1P0 = cos(PPO)
    K = 0
    dist_located = 0
    dist_step = -1
    TIME = 0._dp
    istep = 0
    call PRESSURE()
    if (record) rec(:, 0) = [TIME, X1, Z1, TH1, TH1D, U1, W1]
    sn = sin(TH1)
    cs = cos(TH1)
    do
      ! RK4 on TH1, TH1D, W1, U1 (subroutine RUNGE, IND = 1..4, with NVAR 3 and NDVAR 1).
      if (XCHK < 0._dp) nclamp_ratio = nclamp_ratio + 4
      SX1 = TH1
      SX2 = W1
      SX3 = U1
      SXD = TH1D
      call DERIVS(sn, cs, W1, U1, TH1D, thdd, wd, ud)
      C11 = TH1D*DELTA
      C12 = wd*DELTA
      C13 = ud*DELTA
      CD1 = thdd*DELTA
      TH1 = SX1 + 0.5_dp*C11
      W1 = SX2 + 0.5_dp*C12
      U1 = SX3 + 0.5_dp*C13
      TH1D = SXD + 0.5_dp*CD1
      call DERIVS(sin(TH1), cos(TH1), W1, U1, TH1D, thdd, wd, ud)
      C21 = TH1D*DELTA
      C22 = wd*DELTA
      C23 = ud*DELTA
      CD2 = thdd*DELTA
      TH1 = SX1 + 0.5_dp*C21
      W1 = SX2 + 0.5_dp*C22
      U1 = SX3 + 0.5_dp*C23
      TH1D = SXD + 0.5_dp*CD2
      call DERIVS(sin(TH1), cos(TH1), W1, U1, TH1D, thdd, wd, ud)
      C31 = TH1D*DELTA
      C32 = wd*DELTA
      C33 = ud*DELTA
      CD3 = thdd*DELTA
      TH1 = SX1 + C31
      W1 = SX2 + C32
      U1 = SX3 + C33
      TH1D = SXD + CD3
      call DERIVS(sin(TH1), cos(TH1), W1, U1, TH1D, thdd, wd, ud)
      C41 = TH1D*DELTA
      C42 = wd*DELTA
      C43 = ud*DELTA
      CD4 = thdd*DELTA
      TH1 = SX1 + (C11 + C41 + 2._dp*(C21 + C31))/6.0_dp
      W1 = SX2 + (C12 + C42 + 2._dp*(C22 + C32))/6.0_dp
      U1 = SX3 + (C13 + C43 + 2._dp*(C23 + C33))/6.0_dp
      TH1D = SXD + (CD1 + CD4 + 2.0_dp*(CD2 + CD3))/6.0_dp
      ! 600: the end-of-step velocity relative to the booster; the pitch's sine and cosine also
      ! serve DIST and the next step's first stage.
      sn = sin(TH1)
      cs = cos(TH1)
      U1I = U1*cs + W1*sn
      W1I = -U1*sn + W1*cs
      U1I = U1I - U1B
      W1I = W1I - W1B
      ! X1, Z1 by RUNGE with constant derivatives (NDVAR 0): four equal increments.
      cz = W1I*DELTA
      cx = U1I*DELTA
      Z1 = Z1 + (cz + cz + 2._dp*(cz + cz))/6.0_dp
      X1 = X1 + (cx + cx + 2._dp*(cx + cx))/6.0_dp
      ! RUNGE's clock: +DELTA/2 at stages 1 and 3 of each pass, DELTA taken back between the
      ! two passes; every value a multiple of 2^-9 s, so exactly TIME + DELTA.
      TIME = TIME + DELTA
      call PRESSURE()
      istep = istep + 1
      if (record) rec(:, istep) = [TIME, X1, Z1, TH1, TH1D, U1, W1]
      if (TIME > 0.0195313_dp .and. K == 0) call DIST(sn, cs, istep)
      if (TIME - TSTOP >= 0._dp) exit
      if (istep == MAXSTEP) error stop 'nosecap: more steps than MAXSTEP'
    end do
    nstep = istep
  end subroutine TRAJECTORY

  ! The recorded trajectory, as the listing prints it: a STEP line per step, DIST's report after
  ! the step it was made at, the clamp counts.
  subroutine PRINT_TRAJECTORY()
    integer :: istep
    do istep = 0, nstep
      write (*, FMT_STEP) 'STEP', istep, rec(:, istep)
      if (istep == dist_step) write (*, '(A,2(1X,ES24.16E3),1X,I1)') 'DISTIN', dist_time, &
           dist_in, dist_located
    end do
    write (*, '(A,3(1X,I0))') 'CLAMPS', nclamp_alpha, nclamp_ratio, nclamp_pressure
  end subroutine PRINT_TRAJECTORY

  ! Read the deck: 42 numbers in Table 1 order, list-directed, comment lines skipped.
  subroutine READ_DECK(path)
    character(len=*), intent(in) :: path
    character(len=:), allocatable :: text
    character(len=1024) :: line
    integer :: u, ios, j
    real(dp) :: v(42)
    open (newunit=u, file=path, status='old', action='read', iostat=ios)
    if (ios /= 0) then
      write (0, '(A)') 'nosecap: cannot open the deck '//trim(path)
      stop 2
    end if
    text = ''
    do
      read (u, '(A)', iostat=ios) line
      if (ios /= 0) exit
      line = adjustl(line)
      if (line(1:1) == '#' .or. line(1:1) == '!') cycle
      j = index(line, '!')
      if (j > 0) line(j:) = ' '
      j = index(line, '#')
      if (j > 0) line(j:) = ' '
      text = text//' '//trim(line)
    end do
    close (u)
    read (text, *, iostat=ios) v
    if (ios /= 0) then
      write (0, '(A)') 'nosecap: the deck '//trim(path)//' does not hold 42 numbers'
      stop 2
    end if
    A01 = v(1:12)
    DPR = v(13:24)
    G = v(25); RHO = v(26); XLENG = v(27)
    CPP = v(28); REFD = v(29)
    XI = v(30); ALPH0 = v(31); DYNPR = v(32); GAMMA0 = v(33); THID0 = v(34); DV = v(35)
    WT = v(36); CGP = v(37); XCG = v(38); ZCG = v(39); AREA = v(40)
    XCONE = v(41); ZCONE = v(42)
  end subroutine READ_DECK

end module nosecap_common

program nosecap
  use nosecap_common
  implicit none
  character(len=1024) :: arg, deck
  integer :: i, nargs, ntime, ios
  integer(i8) :: t0, t1, rate
  real(dp) :: checksum, us

  nargs = command_argument_count()
  if (nargs < 1) then
    write (0, '(A)') 'usage: nosecap DECK [proximity|sled] [literal] [time N]'
    stop 2
  end if
  call get_command_argument(1, deck)
  ntime = 0
  i = 2
  do while (i <= nargs)
    call get_command_argument(i, arg)
    select case (trim(arg))
    case ('proximity')
      sled = .false.
    case ('sled')
      sled = .true.
    case ('literal')
      C = 57.29578_dp
      CXT = 57.3_dp
    case ('time')
      i = i + 1
      call get_command_argument(i, arg)
      read (arg, *, iostat=ios) ntime
      if (ios /= 0 .or. ntime < 1) then
        write (0, '(A)') 'nosecap: time needs a positive count'
        stop 2
      end if
    case default
      write (0, '(A)') 'nosecap: unknown argument '//trim(arg)
      stop 2
    end select
    i = i + 1
  end do
  call READ_DECK(trim(deck))

  if (ntime == 0) then
    write (*, '(A)') '# NOSECAP reference: STEP k TIME X1 Z1 TH1 TH1D U1 W1 (ft, rad, s)'
    call TRAJECTORY(.true.)
    call PRINT_TRAJECTORY()
  else
    checksum = 0._dp
    ! Warm-up, then the timed runs.
    do i = 1, min(ntime, 1000)
      call TRAJECTORY(.false.)
    end do
    call system_clock(t0, rate)
    do i = 1, ntime
      call TRAJECTORY(.false.)
      checksum = checksum + X1 + Z1
    end do
    call system_clock(t1)
    us = real(t1 - t0, dp)/real(rate, dp)*1.0e6_dp/real(ntime, dp)
    write (*, '(A,1X,F12.4)') 'US_PER_TRAJECTORY', us
    write (*, '(A,1X,ES24.16E3)') 'CHECKSUM', checksum/real(ntime, dp)
  end if
end program nosecap
