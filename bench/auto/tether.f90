!---------------------------------------------------------------------------
! tether.f90 -- AUTO-07p peer of specs/pull.mem (seed Fig. S1) for bench/.
!
! The same six ODEs of seed Eq. 20 in the membrane area alpha, the same
! seven conditions, parameters and closed-form flat start as the spec.
! AUTO's FUNC is autonomous, so the independent variable is a seventh
! state U(7) = s on [0,1] (U7' = 1, U7(0) = 0).  The area is stretched,
! alpha = 0.5 s^4 (dalpha/ds = 2 s^3), which puts AUTO's 20 mesh
! intervals where the shape changes (the force region near the pole, as
! the spec's graded mesh `cluster 0.08` does for memc); AUTO's adaptive
! mesh (IAD = 3) then redistributes them.
!   PAR(1) = z [nm] (continued, the step is exactly 1 nm: THU = 0)
!   PAR(2) = A, the amplitude of the force density (solved for)
! The force F = 2 pi kappa/R0 * A * int_0^0.5 (1 - step)/a_F dalpha is
! evaluated from A with the closed-form integral (bench/auto/force.py).
! Analytic Jacobians (JAC = 1).
!---------------------------------------------------------------------------
MODULE tether_const
  IMPLICIT NONE
  DOUBLE PRECISION, PARAMETER :: kappa = 20d0, sigma = 0.1d0, R0 = 200d0
  DOUBLE PRECISION, PARAMETER :: aF = 5d-5, g = 4000d0, x0 = 1d-4
  DOUBLE PRECISION, PARAMETER :: lam0 = sigma*R0**2/kappa
END MODULE tether_const

SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  USE tether_const
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
  DOUBLE PRECISION :: x, psi, h, l, lam, s, al, da, dda, th, fd, dfd, ff
  DOUBLE PRECISION :: sn, cs, w, GV(6), GS(6)
  INTEGER :: i
  x = U(1); psi = U(3); h = U(4); l = U(5); lam = U(6); s = U(7)
  al = 0.5d0*s**4
  da = 2d0*s**3
  dda = 6d0*s**2
  th = TANH(g*(al - aF))
  fd = 0.5d0*(1d0 - th)/aF            ! (1 - step(alpha, aF, g))/aF
  dfd = -0.5d0*g*(1d0 - th*th)/aF     ! d fd / d alpha
  ff = PAR(2)*fd
  sn = SIN(psi); cs = COS(psi)
  w = h - sn/x
  GV(1) = cs/x
  GV(2) = sn/x
  GV(3) = (2d0*x*h - sn)/x**2
  GV(4) = l/x**2
  GV(5) = ff*cs + 2d0*h*lam - 2d0*h*w*w
  GV(6) = -ff*sn/x
  DO i = 1, 6
    F(i) = da*GV(i)
  END DO
  F(7) = 1d0
  IF (IJAC == 0) RETURN
  DFDU(1:NDIM,1:NDIM) = 0d0
  ! d G / d U, times dalpha/ds
  DFDU(1,1) = -cs/x**2;            DFDU(1,3) = -sn/x
  DFDU(2,1) = -sn/x**2;            DFDU(2,3) = cs/x
  DFDU(3,1) = -2d0*h/x**2 + 2d0*sn/x**3
  DFDU(3,3) = -cs/x**2;            DFDU(3,4) = 2d0/x
  DFDU(4,1) = -2d0*l/x**3;         DFDU(4,5) = 1d0/x**2
  DFDU(5,1) = -4d0*h*w*sn/x**2
  DFDU(5,3) = -ff*sn + 4d0*h*w*cs/x
  DFDU(5,4) = 2d0*lam - 2d0*w*w - 4d0*h*w
  DFDU(5,6) = 2d0*h
  DFDU(6,1) = ff*sn/x**2;          DFDU(6,3) = -ff*cs/x
  DFDU(1:6,1:6) = da*DFDU(1:6,1:6)
  ! d F / d s: dalpha/ds' G + dalpha/ds dG/dalpha dalpha/ds (through f)
  GS = 0d0
  GS(5) = PAR(2)*dfd*cs
  GS(6) = -PAR(2)*dfd*sn/x
  DO i = 1, 6
    DFDU(i,7) = dda*GV(i) + da*da*GS(i)
  END DO
  IF (IJAC == 1) RETURN
  DFDP(1:NDIM,1:2) = 0d0
  DFDP(5,2) = da*fd*cs
  DFDP(6,2) = -da*fd*sn/x
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  USE tether_const
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  ! the flat patch with A = 0: exact at z = 0 (as the spec's guess)
  PAR(1) = 0d0
  PAR(2) = 0d0
  U(1) = SQRT(T**4 + x0**2)           ! sqrt(2 alpha + x0^2)
  U(2) = 0d0; U(3) = 0d0; U(4) = 0d0; U(5) = 0d0
  U(6) = lam0
  U(7) = T
END SUBROUTINE STPNT

SUBROUTINE BCND(NDIM,PAR,ICP,NBC,U0,U1,FB,IJAC,DBC)
  USE tether_const
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), NBC, IJAC
  DOUBLE PRECISION, INTENT(IN) :: PAR(*), U0(NDIM), U1(NDIM)
  DOUBLE PRECISION, INTENT(OUT) :: FB(NBC)
  DOUBLE PRECISION, INTENT(INOUT) :: DBC(NBC,*)
  FB(1) = U0(1) - x0
  FB(2) = U0(3)
  FB(3) = U0(5)
  FB(4) = U0(2) - PAR(1)/R0
  FB(5) = U1(2)
  FB(6) = U1(3)
  FB(7) = U1(6) - lam0
  FB(8) = U0(7)
  IF (IJAC == 0) RETURN
  DBC(1:NBC,1:2*NDIM+2) = 0d0
  DBC(1,1) = 1d0
  DBC(2,3) = 1d0
  DBC(3,5) = 1d0
  DBC(4,2) = 1d0
  DBC(5,NDIM+2) = 1d0
  DBC(6,NDIM+3) = 1d0
  DBC(7,NDIM+6) = 1d0
  DBC(8,7) = 1d0
  IF (IJAC == 1) RETURN
  DBC(4,2*NDIM+1) = -1d0/R0
END SUBROUTINE BCND

SUBROUTINE ICND
END SUBROUTINE ICND

SUBROUTINE FOPT
END SUBROUTINE FOPT

SUBROUTINE PVLS
END SUBROUTINE PVLS
