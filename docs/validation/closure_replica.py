# Script replica of the steady lumped model (balance of continuum.md eq. (1)) with candidate closures, fitted on one holdup and predicting the other; reproduces the direct route's table. Exploration only (docs/validation.md, 'Why V_w misses'). Run: /usr/bin/python3 docs/validation/closure_replica.py [-v]
import h5py,glob,numpy as np
from scipy.optimize import curve_fit, brentq
fs=sorted(glob.glob('data/dem/H4_theta*.h5'))+sorted(glob.glob('data/dem/campaign/H6_theta*.h5'))
keys=['holdup','angle_deg','V_L','V_b','V_w','lambda','z_cm','width','mu_b','mu_w','Fr_b','Fr_w']
R=[]
for f in fs:
    s=h5py.File(f)['summary'].attrs
    r={k:float(s[k]) for k in keys}; r.update({k+'_e':float(s[k+'_stderr']) for k in keys if k+'_stderr' in s})
    r['f']=f.split('/')[-1]; r['th']=np.radians(r['angle_deg']); r['sq']=np.sqrt(r['holdup']*np.cos(r['th'])); r['FrL']=r['V_L']/r['sq']
    R.append(r)
MUS=0.593; PHI=0.6
def mu(fr,mn,f0): fr=np.maximum(fr,0); return mn+(MUS-mn)*fr/(fr+f0)
def fitmu(rs,b):
    x=np.array([r['Fr_'+b] for r in rs]); y=np.array([r['mu_'+b] for r in rs]); e=np.array([r['mu_'+b+'_e'] for r in rs])
    p,_=curve_fit(mu,x,y,p0=[0.25,7],sigma=e); return p
def wline(x,y,e):
    w=1/e**2; A=np.vstack([x,np.ones_like(x)]).T; Aw=A*np.sqrt(w)[:,None]; return np.linalg.lstsq(Aw,y*np.sqrt(w),rcond=None)[0]
# boundary velocity laws
def bv_fit(rs,b,form):
    y=np.array([r['V_'+b] for r in rs]); e=np.array([r['V_'+b+'_e'] for r in rs])
    if form=='paper':
        x=np.array([r['V_L']/r['holdup']**0.2 for r in rs]); s,c=wline(x,y,e); return lambda V,r:s*V/r['holdup']**0.2+c
    if form=='froude':
        x=np.array([r['FrL'] for r in rs]); sq=np.array([r['sq'] for r in rs]); s,c=wline(x,y/sq,e/sq); return lambda V,r:(s*V/r['sq']+c)*r['sq']
    if form=='froude_pow':
        x=np.array([r['FrL'] for r in rs]); sq=np.array([r['sq'] for r in rs])
        p,_=curve_fit(lambda x,a,q:a*x**q,x,y/sq,p0=[0.5,1.2],sigma=e/sq); return lambda V,r:p[0]*(V/r['sq'])**p[1]*r['sq']
def wl_fit(rs,form):
    lam=np.array([r['lambda'] for r in rs]); le=np.array([r['lambda_e'] for r in rs]); H=np.array([r['holdup'] for r in rs]); W=np.array([r['width'] for r in rs])
    V=np.array([r['V_L'] for r in rs]); c=np.cos([r['th'] for r in rs]); z=np.array([r['z_cm'] for r in rs]); ze=np.array([r['z_cm_e'] for r in rs])
    if form=='direct_p2':
        # lambda = 2/W (K H/(2 phi) + b V^2/cos)
        A=np.vstack([H/(PHI*W),2*V**2/(W*c)]).T; w=1/le; k,b=np.linalg.lstsq(A*w[:,None],lam*w,rcond=None)[0]
        return lambda V,r:2/r['width']*(k*r['holdup']/(2*PHI)+b*V**2/np.cos(r['th'])),(k,b/k)
    if form=='moment_p2':
        K=lam*W/(2*z); ke=K*np.hypot(le/lam,ze/z); wk=1/ke**2; KK=(K*wk).sum()/wk.sum()
        x=V**2/c; ex=z-H/(2*PHI); wz=1/ze**2; a=(x*ex*wz).sum()/(x*x*wz).sum()
        return lambda V,r:2*KK/r['width']*(r['holdup']/(2*PHI)+a*V**2/np.cos(r['th'])),(KK,a)
    if form=='moment_p2_unw':
        K=lam*W/(2*z); KK=K.mean(); x=V**2/c; ex=z-H/(2*PHI); a=(x*ex/z**2).sum()/(x*x/z**2).sum()
        return lambda V,r:2*KK/r['width']*(r['holdup']/(2*PHI)+a*V**2/np.cos(r['th'])),(KK,a)
def predict(train,test,bvf,wlf,verbose=False):
    pb=fitmu(train,'b'); pw=fitmu(train,'w'); vb=bv_fit(train,'b',bvf); vw=bv_fit(train,'w',bvf); lam,cst=wl_fit(train,wlf)
    out=[]
    for r in test:
        def bal(V): return np.tan(r['th'])-mu(vb(V,r)/r['sq'],*pb)-mu(vw(V,r)/r['sq'],*pw)*lam(V,r)
        Vs=np.geomspace(1e-3,1e3,4000); b=np.array([bal(v) for v in Vs]); i=np.argmax(b<=0)
        V=brentq(bal,Vs[i-1],Vs[i]) if i>0 else np.nan
        e=lambda m,d:100*abs(m/d-1)
        out.append((r['f'],e(V,r['V_L']),e(vb(V,r),r['V_b']),e(vw(V,r),r['V_w']),e(lam(V,r),r['lambda'])))
    return out,cst
H4=[r for r in R if r['holdup']==4]; H6=[r for r in R if r['holdup']==6]
import sys
for bvf in ['paper','froude','froude_pow']:
  for wlf in ['direct_p2','moment_p2','moment_p2_unw']:
    for tr,te,n in [(H4,H6,'H4->H6'),(H6,H4,'H6->H4')]:
        o,cst=predict(tr,te,bvf,wlf)
        a=np.array([x[1:] for x in o])
        tgt=np.array([10,15,15,1e9])
        print("%-10s %-13s %s VL %2d/%d VB %2d VW %2d  med VL %.1f VB %.1f VW %.1f lam %.1f  const %s"%(bvf,wlf,n,(a[:,0]<=10).sum(),len(a),(a[:,1]<=15).sum(),(a[:,2]<=15).sum(),*np.median(a,0),np.round(cst,4)))
        if '-v' in sys.argv: 
            for x in o: print("   %-22s VL %5.1f VB %5.1f VW %5.1f lam %5.1f"%x)
print('---- lag law')
def lag(x,D,F1): return x-D*x/(x+F1)
def bv_fit2(rs,b,w=True):
    x=np.array([r['FrL'] for r in rs]); y=np.array([r['Fr_'+b] for r in rs]); e=np.array([r['V_'+b+'_e']/r['sq'] for r in rs])
    p,_=curve_fit(lag,x,y,p0=[10,10],sigma=e if w else None,maxfev=10000); 
    return (lambda V,r:lag(V/r['sq'],*p)*r['sq']),p
_bv=bv_fit
def bv_fit(rs,b,form):
    if form.startswith('lag'): f,p=bv_fit2(rs,b,form=='lag'); print('   ',b,form,np.round(p,3)); return f
    return _bv(rs,b,form)
def wl_direct3(rs):
    lam=np.array([r['lambda'] for r in rs]); le=np.array([r['lambda_e'] for r in rs]); lh=np.array([r['holdup']/(PHI*r['width']) for r in rs]); x=np.array([r['FrL'] for r in rs])
    p,_=curve_fit(lambda x,a,b,c:a+b*x**c,x,lam/lh,p0=[0.8,0.02,1.5],sigma=le/lh,maxfev=10000)
    return (lambda V,r:r['holdup']/(PHI*r['width'])*(p[0]+p[1]*(V/r['sq'])**p[2])),p
_wl=wl_fit
def wl_fit(rs,form): return wl_direct3(rs) if form=='direct3' else _wl(rs,form)
for bvf in ['paper','lag','lag_unw']:
  for wlf in ['direct3','direct_p2','moment_p2','moment_p2_unw']:
    for tr,te,n in [(H4,H6,'H4->H6'),(H6,H4,'H6->H4')]:
        o,cst=predict(tr,te,bvf,wlf)
        a=np.array([x[1:] for x in o])
        print("%-10s %-13s %s VL %2d/%d VB %2d VW %2d  med VL %.1f VB %.1f VW %.1f lam %.1f  const %s"%(bvf,wlf,n,(a[:,0]<=10).sum(),len(a),(a[:,1]<=15).sum(),(a[:,2]<=15).sum(),*np.median(a,0),np.round(cst,4)))
        if '-v' in sys.argv: 
            for x in o: print("   %-22s VL %5.1f VB %5.1f VW %5.1f lam %5.1f"%x)
print('---- closure at DEM V_L')
for form in ['paper','lag','lag_unw','froude','froude_pow']:
  for tr,te,n in [(H4,H6,'H4->H6'),(H6,H4,'H6->H4')]:
    vw=bv_fit(tr,'w',form); vb=bv_fit(tr,'b',form)
    print(form,n,' '.join("%s:%.0f/%.0f"%(r['f'][:-3].replace('_theta','/'),100*(vb(r['V_L'],r)/r['V_b']-1),100*(vw(r['V_L'],r)/r['V_w']-1)) for r in te))
print('---- dilation law')
def dil(x,r0,F1): return x*(r0+(1-r0)*x**2/(x**2+F1**2))
def bv_fit3(rs,b,w=True):
    x=np.array([r['FrL'] for r in rs]); y=np.array([r['Fr_'+b] for r in rs]); e=np.array([r['V_'+b+'_e']/r['sq'] for r in rs])
    p,_=curve_fit(dil,x,y,p0=[0.4,30],sigma=e if w else None,maxfev=10000)
    return (lambda V,r:dil(V/r['sq'],*p)*r['sq']),p
def bv_fit(rs,b,form):
    if form.startswith('dil'): f,p=bv_fit3(rs,b,form=='dil'); print('   ',b,form,np.round(p,3)); return f
    return _bv(rs,b,form)
for form in ['dil','dil_unw']:
  for tr,te,n in [(H4,H6,'H4->H6'),(H6,H4,'H6->H4')]:
    vw=bv_fit(tr,'w',form); vb=bv_fit(tr,'b',form)
    print(form,n,' '.join("%s:%.0f/%.0f"%(r['f'][:-3].replace('_theta','/'),100*(vb(r['V_L'],r)/r['V_b']-1),100*(vw(r['V_L'],r)/r['V_w']-1)) for r in te))
for bvf in ['dil','dil_unw']:
  for wlf in ['direct3','direct_p2','moment_p2','moment_p2_unw']:
    for tr,te,n in [(H4,H6,'H4->H6'),(H6,H4,'H6->H4')]:
        o,cst=predict(tr,te,bvf,wlf)
        a=np.array([x[1:] for x in o])
        print("%-10s %-13s %s VL %2d/%d VB %2d VW %2d  med VL %.1f VB %.1f VW %.1f lam %.1f  const %s"%(bvf,wlf,n,(a[:,0]<=10).sum(),len(a),(a[:,1]<=15).sum(),(a[:,2]<=15).sum(),*np.median(a,0),np.round(cst,4)))
        if '-v' in sys.argv: 
            for x in o: print("   %-22s VL %5.1f VB %5.1f VW %5.1f lam %5.1f"%x)
print('---- mixed: V_b paper, V_w dil')
def bv_fit(rs,b,form):
    if form=='mix': return _bv(rs,b,'paper') if b=='b' else bv_fit3(rs,b,True)[0]
    if form=='mixu': return _bv(rs,b,'paper') if b=='b' else bv_fit3(rs,b,False)[0]
    return _bv(rs,b,form)
for bvf in ['mix','mixu']:
  for wlf in ['direct3','moment_p2']:
    for tr,te,n in [(H4,H6,'H4->H6'),(H6,H4,'H6->H4')]:
        o,cst=predict(tr,te,bvf,wlf)
        a=np.array([x[1:] for x in o])
        print("%-10s %-13s %s VL %2d/%d VB %2d VW %2d  med VL %.1f VB %.1f VW %.1f lam %.1f  const %s"%(bvf,wlf,n,(a[:,0]<=10).sum(),len(a),(a[:,1]<=15).sum(),(a[:,2]<=15).sum(),*np.median(a,0),np.round(cst,4)))
        for x in o: print("   %-22s VL %5.1f VB %5.1f VW %5.1f lam %5.1f"%x)
