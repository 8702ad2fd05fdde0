! NOSECAP, reconstructed from the NASA MSFC technical memorandum (Table 2, the Fortran IV listing
! of program NOSECAP, and Table 1, the data file DCAP), as the independent reference for the
! crate's `legacy` integrator.
!
! The algorithm is the listing's: initial conditions of lines 57-90; the derivative block with the
! aerodynamic table look-ups (subroutine TBL, linear in alpha) and the linear interpolation in the
! separation ratio XCHK between bracketing dX/D curves (lines 159-260); subroutine RUNGE, a classical
! fourth-order Runge-Kutta method driven one stage per call (IND = 1..4), applied to TH1, TH1D, W1
! and U1 with dX/D and the pressure force FP held from the start of the step; then X1, Z1 advanced
! by a second pass of RUNGE with constant derivatives (the end-of-step U, W: Euler); FP looked up at
! the new position; subroutine DIST after TIME > 0.0195313 s, with its linear interpolation of
! DISTIN; the loop ending at the first step at or after TSTOP.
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

  ! Integration step (line 130) and stop time (line 87).
  real(dp), parameter :: DELTA = 0.00390625_dp, TSTOP = 0.16_dp

  ! The data file DCAP.
  real(dp) :: A01(L), DPR(L)
  real(dp) :: G, RHO, XLENG, CPP, REFD, XI, ALPH0, DYNPR, GAMMA0, THID0, DV
  real(dp) :: WT, CGP, XCG, ZCG, AREA, XCONE, ZCONE

  ! Options.
  logical :: sled = .false.
  real(dp) :: C = 57.29577951308232_dp      ! degrees per radian
  real(dp) :: CXT = 57.29577951308232_dp    ! XTAN2's degrees per radian

  ! COMMON /FUNT/ Y, /FIRT/ F, /SECD/ TH1DD with the listing's EQUIVALENCEs:
  ! TH1 = Y(1), W1 = Y(2), U1 = Y(3); TH1D = F(1), W1D = F(2), U1D = F(3).
  real(dp) :: Y(3), F(3), SD(1)

  ! The trajectory's working variables.
  real(dp) :: TIME, X1, Z1, X11, TH11, FP, XCHK, XM, U1B, W1B, ALPHA
  real(dp) :: CN, CA, XCM, AA, XM1, C1P, FA, FN, XMOMEN

  ! Subroutine DIST's saved variables.
  integer :: K
  real(dp) :: XX8, ZZ8
  logical :: have8

  ! Counts of clamped table look-ups.
  integer(i8) :: nclamp_alpha, nclamp_ratio, nclamp_pressure

  ! Printing.
  logical :: emit = .true.
  character(len=*), parameter :: FMT_STEP = '(A,1X,I6,7(1X,ES24.16E3))'

contains

  ! Subroutine TBL: linear interpolation in an ascending table. Clamped at both ends here.
  subroutine TBL(X, YT, XIN, NN, Y1, clamped)
    integer, intent(in) :: NN
    real(dp), intent(in) :: X(NN), YT(NN), XIN
    real(dp), intent(out) :: Y1
    logical, intent(out) :: clamped
    integer :: I
    real(dp) :: DX, DX1, DY
    clamped = .false.
    if (XIN < X(1)) then
      Y1 = YT(1)
      clamped = .true.
      return
    end if
    do I = 1, NN
      if (X(I) - XIN < 0._dp) cycle
      if (X(I) - XIN == 0._dp) then
        Y1 = YT(I)
        return
      end if
      DX = XIN - X(I-1)
      DX1 = X(I) - X(I-1)
      DY = YT(I) - YT(I-1)
      Y1 = YT(I-1) + DY*(DX/DX1)
      return
    end do
    Y1 = YT(NN)
    clamped = .true.
  end subroutine TBL

  ! Aerodynamic look-up: alpha in degrees.
  subroutine TBLA(YT, Y1)
    real(dp), intent(in) :: YT(N)
    real(dp), intent(out) :: Y1
    logical :: clamped
    call TBL(AL, YT, ALPHA, N, Y1, clamped)
  end subroutine TBLA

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

  ! The derivative block (listing lines 125-290): angle of attack, coefficients, forces, moment,
  ! TH1DD, W1D, U1D at the current Y, F(1) with XCHK and FP held.
  subroutine DERIVS()
    real(dp) :: CN1, CN2, CN3, CN4, CN5, CN6, CNC1, CNC2
    real(dp) :: XCM1, XCM2, CA1, CA2, XCMA, CAA, XCHK1, XCHK2
    ALPHA = XTAN2(Y(2), Y(3))
    if (ALPHA < AL(1) .or. ALPHA > AL(N)) nclamp_alpha = nclamp_alpha + 1
    if (XCHK < 0._dp) nclamp_ratio = nclamp_ratio + 1

    ! Normal force: six curves from dX/D = 1 down to 0; at each level, a ratio at or above it
    ! interpolates between this curve and the one above (lines 159-192).
    CNC1 = 0._dp
    XCHK1 = 0._dp
    call TBLA(CNT1, CN1)
    if (XCHK >= 1.0_dp) then
      CN = CN1
      goto 911
    end if
    XCHK1 = 1.0_dp
    CNC1 = CN1
    call TBLA(CNT2, CN2)
    if (XCHK >= 0.5_dp) then
      XCHK2 = 0.5_dp
      CNC2 = CN2
      goto 909
    end if
    XCHK1 = 0.5_dp
    CNC1 = CN2
    call TBLA(CNT3, CN3)
    if (XCHK >= 0.2_dp) then
      XCHK2 = 0.2_dp
      CNC2 = CN3
      goto 909
    end if
    XCHK1 = 0.2_dp
    CNC1 = CN3
    call TBLA(CNT4, CN4)
    if (XCHK >= 0.1_dp) then
      XCHK2 = 0.1_dp
      CNC2 = CN4
      goto 909
    end if
    XCHK1 = 0.1_dp
    CNC1 = CN4
    call TBLA(CNT5, CN5)
    if (XCHK >= 0.05_dp) then
      XCHK2 = 0.05_dp
      CNC2 = CN5
      goto 909
    end if
    XCHK1 = 0.05_dp
    CNC1 = CN5
    call TBLA(CNT6, CN6)
    if (XCHK >= 0.0_dp) then
      XCHK2 = 0.0_dp
      CNC2 = CN6
      goto 909
    end if
    CN = CN6
    goto 911
909 CN = ((XCHK - XCHK1)/(XCHK1 - XCHK2))*(CNC1 - CNC2) + CNC1
911 continue

    ! Axial force and pitching moment: four curves from dX/D = 0 up to 1; at each level a ratio
    ! below it interpolates between this curve and the one below (lines 193-260).
    XCHK1 = 0._dp
    XCM1 = 0._dp
    CA1 = 0._dp
    call TBLA(XCMT4, XCMA)
    call TBLA(CAT4, CAA)
    if (XCHK < 0.0_dp) then
      XCM = XCMA
      CA = CAA
      goto 711
    end if
    XCHK1 = 0.0_dp
    XCM1 = XCMA
    CA1 = CAA
    call TBLA(XCMT3, XCMA)
    call TBLA(CAT3, CAA)
    if (XCHK < 0.2_dp) then
      XCHK2 = 0.2_dp
      XCM2 = XCMA
      CA2 = CAA
      goto 709
    end if
    XCHK1 = 0.2_dp
    XCM1 = XCMA
    CA1 = CAA
    call TBLA(XCMT2, XCMA)
    call TBLA(CAT2, CAA)
    if (XCHK < 0.5_dp) then
      XCHK2 = 0.5_dp
      XCM2 = XCMA
      CA2 = CAA
      goto 709
    end if
    XCHK1 = 0.5_dp
    XCM1 = XCMA
    CA1 = CAA
    ! 700: THIS IS FOR XCHK=1.0
    call TBLA(XCMT1, XCMA)
    call TBLA(CAT1, CAA)
    XCHK2 = 1.0_dp
    XCM2 = XCMA
    CA2 = CAA
    if (XCHK >= 1.0_dp) goto 710
709 XCM = ((XCHK - XCHK1)/(XCHK1 - XCHK2))*(XCM1 - XCM2) + XCM1
    CA = ((XCHK - XCHK1)/(XCHK1 - XCHK2))*(CA1 - CA2) + CA1
    goto 711
710 XCM = XCMA
    CA = CAA
711 continue

    AA = 0.5_dp*RHO*(Y(3)*Y(3) + Y(2)*Y(2))*AREA
    XM1 = AA*XCM*(REFD/12.0_dp)
    C1P = -(XLENG/12.0_dp)*(CGP - CPP)
    FA = -AA*CA
    FN = -AA*CN
    SD(1) = ((C1P*FN) + XM1)/XI
    XMOMEN = SD(1)*XI
    F(2) = (1.0_dp/XM)*(XM*Y(3)*F(1) + XM*G*cos(Y(1)) + FN)
    F(3) = (1.0_dp/XM)*(-XM*Y(2)*F(1) - XM*G*sin(Y(1)) + FA + FP)
  end subroutine DERIVS

  ! Subroutine RUNGE (listing lines 351-403): one Runge-Kutta stage per call. KUTTA is the stage,
  ! NVAR the number of variables integrated once (Y from F), NDVAR the number integrated twice
  ! (F from the second derivatives SD).
  subroutine RUNGE(KUTTA, T, DT, NVAR, NDVAR)
    integer, intent(in) :: KUTTA, NVAR, NDVAR
    real(dp), intent(inout) :: T
    real(dp), intent(in) :: DT
    real(dp), save :: SX(3), SXD(1), C1(3), C2(3), C3(3), C4(3), CD1(1), CD2(1), CD3(1), CD4(1)
    integer :: I
    select case (KUTTA)
    case (1)
      do I = 1, NVAR
        SX(I) = Y(I)
        C1(I) = F(I)*DT
        Y(I) = SX(I) + 0.5_dp*C1(I)
      end do
      do I = 1, NDVAR
        SXD(I) = F(I)
        CD1(I) = SD(I)*DT
        F(I) = SXD(I) + 0.5_dp*CD1(I)
      end do
      T = T + 0.5_dp*DT
    case (2)
      do I = 1, NVAR
        C2(I) = F(I)*DT
        Y(I) = SX(I) + 0.5_dp*C2(I)
      end do
      do I = 1, NDVAR
        CD2(I) = SD(I)*DT
        F(I) = SXD(I) + 0.5_dp*CD2(I)
      end do
    case (3)
      do I = 1, NVAR
        C3(I) = F(I)*DT
        Y(I) = SX(I) + C3(I)
      end do
      do I = 1, NDVAR
        CD3(I) = SD(I)*DT
        F(I) = SXD(I) + CD3(I)
      end do
      T = T + 0.5_dp*DT
    case (4)
      do I = 1, NVAR
        C4(I) = F(I)*DT
        Y(I) = SX(I) + (C1(I) + C4(I) + 2._dp*(C2(I) + C3(I)))/6.0_dp
      end do
      do I = 1, NDVAR
        CD4(I) = SD(I)*DT
        F(I) = SXD(I) + (CD1(I) + CD4(I) + 2.0_dp*(CD2(I) + CD3(I)))/6.0_dp
      end do
    end select
  end subroutine RUNGE

  ! X11 (inches along the mated axis), XCHK and FP at the current X1, Z1.
  subroutine PRESSURE()
    real(dp) :: DPRE
    logical :: clamped
    X11 = (X1*cos(TH11) - Z1*sin(TH11))*12._dp
    call TBL(A01, DPR, X11, L, DPRE, clamped)
    if (clamped) nclamp_pressure = nclamp_pressure + 1
    FP = -DPRE*AREA*144._dp
    if (sled) then
      XCHK = 1._dp
    else
      XCHK = X11/REFD
    end if
  end subroutine PRESSURE

  ! Subroutine DIST: the thruster-post corner against the drogue-pack envelope line.
  subroutine DIST(TH1S)
    real(dp), intent(in) :: TH1S
    real(dp), parameter :: XX1 = -2.552083_dp, ZZ1 = 2.505367_dp
    real(dp), parameter :: XX2 = -2.125_dp, ZZ2 = 2.516667_dp, PP = .3131086_dp
    real(dp) :: S0, C0, XX3, ZZ3, S, CC, XX5, ZZ5, XX6, ZZ6, PPO, S1, C1, XX7, ZZ7, XXX
    if (K == 1) return
    S0 = sin(TH11)
    C0 = cos(TH11)
    XX3 = XX2*C0 + ZZ2*S0
    ZZ3 = ZZ2*C0 - XX2*S0
    S = sin(TH1S)
    CC = cos(TH1S)
    XX5 = X1 + XX1*CC + ZZ1*S
    ZZ5 = Z1 + ZZ1*CC - XX1*S
    XX6 = XX5 - XX3
    ZZ6 = ZZ5 - ZZ3
    PPO = -TH11 - PP
    S1 = sin(PPO)
    C1 = cos(PPO)
    XX7 = XX6*C1 + ZZ6*S1
    ZZ7 = ZZ6*C1 - XX6*S1
    if (.not. (ZZ7 < 0._dp)) then
      XX8 = XX7
      ZZ8 = ZZ7
      have8 = .true.
      return
    end if
    if (have8) then
      XXX = (XX7 - ((ZZ7*(XX8 - XX7))/(ZZ8 - ZZ7)))*12._dp
      if (emit) write (*, '(A,2(1X,ES24.16E3),1X,I1)') 'DISTIN', TIME, XXX, 1
    else
      ! Across the line at the first check: nothing to interpolate from (the original would use
      ! unset XX8, ZZ8); report where the corner is.
      XXX = XX7*12._dp
      if (emit) write (*, '(A,2(1X,ES24.16E3),1X,I1)') 'DISTIN', TIME, XXX, 0
    end if
    K = 1
  end subroutine DIST

  subroutine EMIT_STEP(istep)
    integer, intent(in) :: istep
    if (emit) write (*, FMT_STEP) 'STEP', istep, TIME, X1, Z1, Y(1), F(1), Y(3), Y(2)
  end subroutine EMIT_STEP

  ! One trajectory: the main program from line 57 to the TSTOP test.
  subroutine TRAJECTORY()
    real(dp) :: ALPH, GAMMA, TH1, UUU, U1I, W1I, TH1DS, TH1S, W1S, U1S
    integer :: IND, istep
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
    SD(1) = 0._dp
    F(1) = THID0/C
    TH11 = TH1
    Y(1) = TH1
    Y(3) = U1I*cos(TH1) - W1I*sin(TH1) + DV
    Y(2) = U1I*sin(TH1) + W1I*cos(TH1)
    X1 = XCG
    Z1 = ZCG
    K = 0
    have8 = .false.
    XX8 = 0._dp
    ZZ8 = 0._dp
    XM = WT/G
    TIME = 0._dp
    istep = 0
    call PRESSURE()
    call EMIT_STEP(istep)
    do
      ! RK4 on TH1, TH1D, W1, U1 (CALL RUNGE(IND,TIME,DELT,3,1), IND = 1..4).
      do IND = 1, 4
        call DERIVS()
        call RUNGE(IND, TIME, DELTA, 3, 1)
      end do
      ! 600: the end-of-step velocity relative to the booster.
      U1I = Y(3)*cos(Y(1)) + Y(2)*sin(Y(1))
      W1I = -Y(3)*sin(Y(1)) + Y(2)*cos(Y(1))
      U1I = U1I - U1B
      W1I = W1I - W1B
      ! X1, Z1 by RUNGE with constant derivatives (CALL RUNGE(IND,TIME,DELT,3,0)).
      TH1DS = F(1)
      TH1S = Y(1)
      W1S = Y(2)
      U1S = Y(3)
      F(1) = 0._dp
      F(2) = W1I
      F(3) = U1I
      Y(1) = 0._dp
      Y(2) = Z1
      Y(3) = X1
      TIME = TIME - DELTA
      do IND = 1, 4
        call RUNGE(IND, TIME, DELTA, 3, 0)
      end do
      Z1 = Y(2)
      X1 = Y(3)
      call PRESSURE()
      F(1) = TH1DS
      Y(1) = TH1S
      Y(2) = W1S
      Y(3) = U1S
      istep = istep + 1
      call EMIT_STEP(istep)
      if (TIME > 0.0195313_dp) call DIST(TH1S)
      if (TIME - TSTOP >= 0._dp) exit
    end do
    if (emit) write (*, '(A,3(1X,I0))') 'CLAMPS', nclamp_alpha, nclamp_ratio, nclamp_pressure
  end subroutine TRAJECTORY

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
    call TRAJECTORY()
  else
    emit = .false.
    checksum = 0._dp
    ! Warm-up, then the timed runs.
    do i = 1, min(ntime, 1000)
      call TRAJECTORY()
    end do
    call system_clock(t0, rate)
    do i = 1, ntime
      call TRAJECTORY()
      checksum = checksum + X1 + Z1
    end do
    call system_clock(t1)
    us = real(t1 - t0, dp)/real(rate, dp)*1.0e6_dp/real(ntime, dp)
    write (*, '(A,1X,F12.4)') 'US_PER_TRAJECTORY', us
    write (*, '(A,1X,ES24.16E3)') 'CHECKSUM', checksum/real(ntime, dp)
  end if
end program nosecap
