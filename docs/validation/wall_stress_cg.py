# Side-wall stress from the CG fields of the H = 6 runs with stresses (docs/calibration.md, 'The side-wall stress in the CG fields'). Run: /usr/bin/python3 docs/validation/wall_stress_cg.py
import h5py,glob,numpy as np, warnings; warnings.simplefilter('ignore')
print("run | lambda | lambda_cg (2∫σ_yy,wall dz/(W H g cosθ)) | ∫σ_zz,centre/(H g cosθ z_cm) | ∫σ_zz,wall/∫σ_zz,centre | K_wall=∫σ_yy,w/∫σ_zz,w | K_eff=∫σ_yy,w/∫σ_zz,c | λW/(2z_cm) | kinetic share of σ_yy,wall | mass above z_max")
for f in sorted(glob.glob('data/dem/campaign/H6_theta*.h5')):
    h=h5py.File(f); F=h['fields']
    if 'stress_yy' not in F: continue
    y=F['y'][:]; z=F['z'][:]; syy=F['stress_yy'][:].astype(float); szz=F['stress_zz'][:].astype(float); phi=F['phi'][:].astype(float); T=F['T'][:].astype(float)
    W=F.attrs['width']; s=h['summary'].attrs; dz=z[1]-z[0]
    th=np.radians(s['angle_deg']); H=s['holdup']; g=H*np.cos(th)
    iw=np.where((y<1.0)|(y>W-1.0))[0]; ic=np.where(np.abs(y-W/2)<W/4)[0]
    I=lambda a,c: np.nansum(np.nanmean(a[:,c],1))*dz
    Fy=I(syy,iw); Zw=I(szz,iw); Zc=I(szz,ic)
    kin=I(np.nan_to_num(phi*T)*6/np.pi,iw)
    mass=np.nansum(np.nanmean(phi,1))*dz*6/np.pi # grains per unit base area (rho=phi*6/pi)
    print("%s | %.3f | %.3f | %.3f | %.3f | %.2f | %.3f | %.3f | %.2f | %.2f"%(f.split('/')[-1][:-3],s['lambda'],2*Fy/(W*g),Zc/(g*s['z_cm']),Zw/Zc,Fy/Zw,Fy/Zc,s['lambda']*W/(2*s['z_cm']),kin/Fy,1-mass/H))
